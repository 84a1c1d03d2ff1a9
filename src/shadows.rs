//! How a scene's shadow maps are laid out: which layers each shadow-casting
//! light gets, and each layer's view and projection, fitted to the objects'
//! bounding sphere (so every caster and receiver is inside every map):
//!
//! - a directional light: one orthographic layer looking along the light;
//! - a spot light of cutoff up to 60 degrees: one perspective layer down
//!   its axis, a little wider than its cone;
//! - a point light (or a wider spot): six 90-degree layers, a cube's faces
//!   (+X -X +Y -Y +Z -Z, as `glsl/shadows.glsl` picks them), each widened
//!   by a few texels so filtering near a face's edge stays on the face.
//!
//! The bias is not a scene key: `glsl/shadows.glsl` derives it from each
//! layer's texel footprint (`Layer::texel`) and the surface's slope.

use glam::{DMat4, DVec3};

use crate::light::LightKind;
use crate::mesh::Mesh;
use crate::scene::Scene;

/// One shadow-map layer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layer {
    /// The scene's light it is for.
    pub light: usize,
    /// World space to the layer's clip space (depth 0..1).
    pub world_to_clip: DMat4,
    pub perspective: bool,
    /// A texel's footprint in world units (orthographic), or per unit of
    /// distance along the layer's axis (perspective).
    pub texel: f64,
    /// The depth range's near and far distances.
    pub near: f64,
    pub far: f64,
}

/// The layers of a scene's shadow maps.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Plan {
    pub layers: Vec<Layer>,
    /// Per scene light: its first layer and its layer count (0: no shadow).
    pub light_layers: Vec<(u32, u32)>,
    /// Texels a side of every layer.
    pub size: u32,
}

/// Spot lights wider than this get a cube, as point lights do.
const MAX_SPOT_CUTOFF: f64 = 60.0;

/// A unit vector not parallel to `d`, to aim a view along `d`.
fn up_for(d: DVec3) -> DVec3 {
    if d.normalize().y.abs() > 0.99 {
        DVec3::Z
    } else {
        DVec3::Y
    }
}

/// The near and far distances along a view from `eye` that hold the sphere.
fn depth_range(eye: DVec3, centre: DVec3, radius: f64) -> (f64, f64) {
    let distance = eye.distance(centre);
    let far = (distance + radius) * 1.01 + 1e-6;
    let near = (distance - radius) * 0.99;
    (near.max(far * 1e-4), far)
}

/// The layers of `scene`'s shadow-casting lights; `meshes` are its objects'.
pub fn plan(scene: &Scene, meshes: &[Mesh]) -> Plan {
    let mut plan = Plan {
        size: scene.lighting.shadow_map,
        ..Plan::default()
    };
    let bounds = crate::mesh::world_bounds(scene, meshes);
    for (index, light) in scene.lights.iter().enumerate() {
        let first = plan.layers.len() as u32;
        let Some((centre, radius)) = bounds.filter(|_| light.shadow) else {
            plan.light_layers.push((first, 0));
            continue;
        };
        let radius = radius.max(1e-6);
        let size = f64::from(plan.size);
        let mut push = |view: DMat4, projection: DMat4, perspective, texel, near, far| {
            plan.layers.push(Layer {
                light: index,
                world_to_clip: projection * view,
                perspective,
                texel,
                near,
                far,
            });
        };
        match light.kind {
            LightKind::Directional { to_light } => {
                let eye = centre + to_light * (2.0 * radius);
                let view = DMat4::look_at_rh(eye, centre, up_for(to_light));
                let (near, far) = (radius * 0.99, radius * 3.01);
                let projection =
                    DMat4::orthographic_rh(-radius, radius, -radius, radius, near, far);
                push(view, projection, false, 2.0 * radius / size, near, far);
            }
            LightKind::Spot {
                position,
                direction,
                cutoff,
                ..
            } if cutoff <= MAX_SPOT_CUTOFF => {
                let view = DMat4::look_at_rh(position, position + direction, up_for(direction));
                let half = (cutoff + 2.0).to_radians();
                let (near, far) = depth_range(position, centre, radius);
                let projection = DMat4::perspective_rh(2.0 * half, 1.0, near, far);
                push(view, projection, true, 2.0 * half.tan() / size, near, far);
            }
            LightKind::Point { position } | LightKind::Spot { position, .. } => {
                // Four texels of margin on each side of each face.
                let half = (1.0 + 8.0 / size).atan();
                let (near, far) = depth_range(position, centre, radius);
                for (axis, up) in [
                    (DVec3::X, DVec3::Y),
                    (-DVec3::X, DVec3::Y),
                    (DVec3::Y, DVec3::Z),
                    (-DVec3::Y, DVec3::Z),
                    (DVec3::Z, DVec3::Y),
                    (-DVec3::Z, DVec3::Y),
                ] {
                    let view = DMat4::look_at_rh(position, position + axis, up);
                    let projection = DMat4::perspective_rh(2.0 * half, 1.0, near, far);
                    push(view, projection, true, 2.0 * half.tan() / size, near, far);
                }
            }
        }
        let count = plan.layers.len() as u32 - first;
        plan.light_layers.push((first, count));
    }
    plan
}

/// The layers (a bit each) whose view a sphere of world-space `centre` and
/// `radius` may be seen in: a caster is drawn into those only.
pub fn layers_seeing(plan: &Plan, centre: DVec3, radius: f64) -> u128 {
    let mut mask = 0u128;
    for (i, layer) in plan.layers.iter().enumerate().take(128) {
        let m = layer.world_to_clip;
        let row = |k: usize| m.row(k);
        // Vulkan's clip volume: -w <= x, y <= w and 0 <= z <= w.
        let planes = [
            row(3) + row(0),
            row(3) - row(0),
            row(3) + row(1),
            row(3) - row(1),
            row(2),
            row(3) - row(2),
        ];
        let outside = planes.iter().any(|p| {
            let n = p.truncate();
            let len = n.length();
            len > 0.0 && (n.dot(centre) + p.w) / len < -radius
        });
        if !outside {
            mask |= 1 << i;
        }
    }
    mask
}

/// `ShadowLayer` of `glsl/shadows.glsl`, std430.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuShadowLayer {
    pub eye_to_clip: [f32; 16],
    pub info: [f32; 4],
}

/// The `Shadows` buffer of `glsl/shadows.glsl` for a camera's `view`: the
/// header (the camera's rotation back to world axes, each light's layers)
/// and every layer (at least one, so the array is never empty).
pub fn gpu_bytes(plan: &Plan, view: &DMat4) -> Vec<u8> {
    let eye_to_world = view.inverse();
    let mut bytes: Vec<u8> = Vec::new();
    let f32s = |m: DMat4| m.to_cols_array().map(|v| v as f32);
    bytes.extend_from_slice(bytemuck::cast_slice(&f32s(eye_to_world)));
    let mut light_layers = [[0i32; 4]; crate::light::MAX_LIGHTS];
    for (slot, (first, count)) in light_layers.iter_mut().zip(&plan.light_layers) {
        *slot = [*first as i32, *count as i32, 0, 0];
    }
    bytes.extend_from_slice(bytemuck::cast_slice(&light_layers));
    let layers: Vec<GpuShadowLayer> = plan
        .layers
        .iter()
        .map(|l| GpuShadowLayer {
            eye_to_clip: f32s(l.world_to_clip * eye_to_world),
            info: [
                l.texel as f32,
                if l.perspective { 1.0 } else { 0.0 },
                l.near as f32,
                l.far as f32,
            ],
        })
        .collect();
    if layers.is_empty() {
        bytes.extend_from_slice(bytemuck::bytes_of(&GpuShadowLayer::zeroed()));
    } else {
        bytes.extend_from_slice(bytemuck::cast_slice(&layers));
    }
    bytes
}

use bytemuck::Zeroable as _;
