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
//!
//! Built-in spheres, planes and cubes need no map: with `shadow_method`
//! `auto` (the default) or `ray-cast`, each shadow ray is tested against
//! their exact shapes (`RayTest`), as the analytic reference does. A
//! tessellated sphere then casts the exact sphere's shadow; its polygon,
//! inscribed in that sphere, would cast one smaller by at most
//! r (1 - cos(pi / segments)), 0.12% of the radius at the default 64
//! segments. Lights get maps only where some caster is not ray-cast.

use glam::{DMat4, DVec3};

use crate::light::LightKind;
use crate::mesh::Mesh;
use crate::scene::schema::ShadowMethod;
use crate::scene::{Object, Scene};

pub use crate::scene::{ray_tests_of, ShadowShape as Shape, MAX_RAY_TESTS};

impl Shape {
    /// The radius of a sphere about the origin that holds the shape.
    fn bound(self) -> f64 {
        match self {
            Shape::Sphere => 1.0,
            Shape::Plane => std::f64::consts::SQRT_2,
            Shape::Cube => 3f64.sqrt(),
        }
    }
}

/// The ray tests a scene would have if every ray-castable caster were
/// ray-cast: shadow-casting lights times those casters.
pub fn ray_tests(scene: &Scene) -> usize {
    ray_tests_of(&scene.lights, &scene.objects)
}

/// The most ray tests `auto` makes. On lavapipe each test costs a
/// 1024 x 1024 frame about 11 ms (every fragment runs every test) and a
/// point light's 2048-texel maps about 70 ms: past 8 tests, maps are
/// cheaper (`examples/shadow-bench.toml`, docs/shadows.md).
pub const AUTO_RAY_TESTS: usize = 8;

/// Most round spheres' ray tests compiled into a pipeline as
/// specialization constants (`glsl/shadows.glsl` SPEC_RAYS), and their
/// constants (centre, radius, object * 32 + 16 if the light is inside +
/// light, each).
pub const MAX_SPEC_RAYS: usize = 32;
pub const SPEC_RAY_VALUES: usize = 5 * MAX_SPEC_RAYS;

/// A round sphere's ray test, compiled into the pipeline: no uniform read,
/// about 1 ms a test on a 1024 x 1024 frame on lavapipe (against 11 ms
/// read from uniforms). Only for a scene prepared for one camera: the
/// constants are in eye space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpecRay {
    pub light: usize,
    pub object: usize,
    /// World space.
    pub centre: DVec3,
    pub radius: f64,
    /// The light is inside the sphere (or on it): the exact test is
    /// compiled, not the cheaper ball test.
    pub light_inside: bool,
}

/// The centre and radius of a sphere object scaled alike on every axis
/// (the linear part a multiple of a rotation).
fn round_sphere(o: &Object) -> Option<(DVec3, f64)> {
    if o.shadow_shape() != Some(Shape::Sphere) {
        return None;
    }
    let m = glam::DMat3::from_mat4(o.transform);
    let gram = m.transpose() * m;
    let s2 = gram.x_axis.x;
    let round = (0..3).all(|i| {
        (0..3).all(|j| {
            let expected = if i == j { s2 } else { 0.0 };
            (gram.col(i)[j] - expected).abs() <= 1e-12 * s2
        })
    });
    (round && s2 > 0.0).then(|| (o.transform.transform_point3(DVec3::ZERO), s2.sqrt()))
}

/// (compiled in, read from uniforms): how the ray tests of a scene whose
/// every castable caster is ray-cast would split. Compiled-in tests need a
/// scene prepared for one camera (`Lighting::constant_lights`).
fn test_split(scene: &Scene) -> (usize, usize) {
    let lights = scene.lights.iter().filter(|l| l.shadow).count();
    let round = if scene.lighting.constant_lights {
        scene
            .objects
            .iter()
            .filter(|o| o.cast_shadows && round_sphere(o).is_some())
            .count()
    } else {
        0
    };
    let spec = (lights * round).min(MAX_SPEC_RAYS);
    (spec, ray_tests(scene) - spec)
}

/// Per object: whether its shadow is ray-cast (rather than drawn into maps).
/// `auto` ray-casts every caster it can unless more than `AUTO_RAY_TESTS`
/// tests would read their shapes from uniforms (round spheres, up to
/// `MAX_SPEC_RAYS`, are compiled in), when all are mapped.
pub fn by_rays(scene: &Scene) -> Vec<bool> {
    let all = || scene.objects.iter().map(Object::casts_by_ray).collect();
    match scene.lighting.shadow_method {
        ShadowMethod::Map => vec![false; scene.objects.len()],
        ShadowMethod::RayCast => all(),
        ShadowMethod::Auto if test_split(scene).1 <= AUTO_RAY_TESTS => all(),
        ShadowMethod::Auto => vec![false; scene.objects.len()],
    }
}

/// The plan's compiled-in tests as `PipelineKey::spec_ray_values`, for the
/// camera's `view`.
pub fn spec_values(plan: &Plan, view: &DMat4) -> [u32; SPEC_RAY_VALUES] {
    let mut values = [0u32; SPEC_RAY_VALUES];
    for (k, r) in plan.spec.iter().enumerate() {
        let c = view.transform_point3(r.centre);
        let id = (r.object * 32 + usize::from(r.light_inside) * 16 + r.light) as i32;
        values[5 * k..5 * k + 5].copy_from_slice(&[
            (c.x as f32).to_bits(),
            (c.y as f32).to_bits(),
            (c.z as f32).to_bits(),
            (r.radius as f32).to_bits(),
            id as u32,
        ]);
    }
    values
}

/// The shapes (a bit each, `Shape as u32`) the plan's ray tests meet.
pub fn shape_bits(plan: &Plan) -> u32 {
    plan.rays
        .iter()
        .fold(0, |bits, r| bits | 1 << (r.shape as u32))
}

/// One light's test of one ray-cast caster, in world space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayTest {
    pub object: usize,
    pub shape: Shape,
    pub world_to_object: DMat4,
    /// A sphere holding the shape.
    pub centre: DVec3,
    pub radius: f64,
    /// For a point or spot light: the cone from the light that holds the
    /// bound (its unit axis and the cosine of its half angle; -2 when the
    /// light is inside the bound) and the bound's nearest distance from the
    /// light. None for a directional light (the bound's cylinder is tested).
    pub cone: Option<(DVec3, f64, f64)>,
}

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
    /// The ray-cast casters' tests, light by light.
    pub rays: Vec<RayTest>,
    /// Per scene light: its first test in `rays` and its test count.
    pub light_rays: Vec<(u32, u32)>,
    /// The round spheres' tests compiled into the pipelines.
    pub spec: Vec<SpecRay>,
}

impl Plan {
    /// Whether some light casts a shadow, by map or by ray.
    pub fn any(&self) -> bool {
        !self.layers.is_empty() || !self.rays.is_empty() || !self.spec.is_empty()
    }
}

/// Most shadow-map layers a frame has: six for each light.
pub const MAX_LAYERS: usize = 6 * crate::light::MAX_LIGHTS;

/// Bytes of the `Shadows` uniforms.
pub const GPU_BYTES: usize =
    64 + 16 * crate::light::MAX_LIGHTS + 80 * MAX_LAYERS + 96 * MAX_RAY_TESTS;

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

/// The layers of `scene`'s shadow-casting lights and the ray tests of its
/// ray-cast casters; `meshes` are its objects'. The frame plan has decided
/// which casters are ray-cast (`by_rays`) and whether the scene needs maps
/// (`maps`: some light casts shadows and some caster is not ray-cast).
pub fn plan_with(scene: &Scene, meshes: &[Mesh], by_rays: &[bool], maps: bool) -> Plan {
    let bounds = crate::mesh::world_bounds(scene, meshes);
    let mut plan = Plan {
        size: scene.lighting.shadow_map,
        ..Plan::default()
    };
    for (index, light) in scene.lights.iter().enumerate() {
        let first = plan.rays.len() as u32;
        if light.shadow {
            for (i, o) in scene.objects.iter().enumerate() {
                if !by_rays[i] || !may_shadow(scene, meshes, i, &light.kind) {
                    continue;
                }
                let compiled = scene.lighting.constant_lights && plan.spec.len() < MAX_SPEC_RAYS;
                match round_sphere(o).filter(|_| compiled) {
                    Some((centre, radius)) => plan.spec.push(SpecRay {
                        light: index,
                        object: i,
                        centre,
                        radius,
                        light_inside: match light.kind {
                            LightKind::Directional { .. } => false,
                            LightKind::Point { position } | LightKind::Spot { position, .. } => {
                                position.distance(centre) <= radius * (1.0 + 1e-6)
                            }
                        },
                    }),
                    None => plan.rays.extend(ray_test(i, o, &light.kind)),
                }
            }
        }
        plan.light_rays
            .push((first, plan.rays.len() as u32 - first));
        let first = plan.layers.len() as u32;
        let Some((centre, radius)) = bounds.filter(|_| light.shadow && maps) else {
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

/// Whether caster `index` may shadow some other receiver from light
/// `kind`. Only a plane is ever found not to: a point is in its shadow
/// only beyond its plane as the light sees it, and when every other
/// receiver lies on the light's side, the plane's test is left out.
fn may_shadow(scene: &Scene, meshes: &[Mesh], index: usize, kind: &LightKind) -> bool {
    let caster = &scene.objects[index];
    if caster.shadow_shape() != Some(Shape::Plane) {
        return true;
    }
    let m = caster.transform;
    let origin = m.transform_point3(DVec3::ZERO);
    let normal = crate::scene::camera::normal_matrix(&m) * DVec3::Y;
    let side = match *kind {
        LightKind::Directional { to_light } => normal.dot(to_light),
        LightKind::Point { position } | LightKind::Spot { position, .. } => {
            normal.dot(position - origin)
        }
    };
    if side == 0.0 || !side.is_finite() {
        return true;
    }
    // The plane's normal towards the light's side, and a tolerance of the
    // scene's scale for receivers resting on it.
    let n = normal.normalize() * side.signum();
    let tolerance = 1e-9 * (1.0 + origin.length());
    scene
        .objects
        .iter()
        .zip(meshes)
        .enumerate()
        .any(|(i, (o, mesh))| {
            if i == index || !o.receive_shadows {
                return false;
            }
            let nearest = if o.shadow_shape() == Some(Shape::Sphere) {
                // The ellipsoid M u (|u| = 1) reaches -|M^T n| along n.
                let centre = o.transform.transform_point3(DVec3::ZERO);
                let linear = glam::DMat3::from_mat4(o.transform);
                n.dot(centre - origin) - (linear.transpose() * n).length()
            } else {
                mesh.positions
                    .iter()
                    .map(|p| n.dot(o.transform.transform_point3(*p) - origin))
                    .fold(f64::INFINITY, f64::min)
            };
            nearest < -tolerance
        })
}

/// Light `kind`'s test of object `index`'s exact shape.
fn ray_test(index: usize, object: &Object, kind: &LightKind) -> Option<RayTest> {
    let shape = object.shadow_shape()?;
    let m = object.transform;
    let centre = m.transform_point3(DVec3::ZERO);
    // The Frobenius norm of the linear part bounds how far it moves a unit
    // vector; a little more covers the GPU's 32-bit arithmetic.
    let linear = [m.x_axis, m.y_axis, m.z_axis].map(|c| c.truncate().length_squared());
    let radius = (linear.iter().sum::<f64>().sqrt() * shape.bound()) * (1.0 + 1e-4);
    let cone = match *kind {
        LightKind::Directional { .. } => None,
        LightKind::Point { position } | LightKind::Spot { position, .. } => {
            let v = centre - position;
            let distance = v.length();
            Some(if distance <= radius * 1.001 {
                (DVec3::Z, -2.0, -1.0)
            } else {
                let sin = radius / distance;
                (
                    v / distance,
                    (1.0 - sin * sin).sqrt() - 1e-5,
                    distance - radius,
                )
            })
        }
    };
    Some(RayTest {
        object: index,
        shape,
        world_to_object: m.inverse(),
        centre,
        radius,
        cone,
    })
}

/// Most texels a side `quality = "auto"` gives a map (`Renderer::plan`
/// fits the size by measuring): a point light's six 4096-texel faces are
/// 400 MB of depth.
pub const AUTO_MAX_SIZE: u32 = 4096;

/// The smallest size the fit tries.
pub const AUTO_MIN_SIZE: u32 = 256;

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

/// `ShadowCaster` of `glsl/shadows.glsl`, std430.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuShadowCaster {
    pub eye_to_object: [f32; 16],
    pub cull: [f32; 4],
    pub info: [f32; 4],
}

/// The `Shadows` buffer of `glsl/shadows.glsl` for a camera's `view`: the
/// header (the camera's rotation back to world axes, each light's layers
/// and ray tests), `MAX_LAYERS` layers and `MAX_RAY_TESTS` ray tests.
pub fn gpu_bytes(plan: &Plan, view: &DMat4) -> Vec<u8> {
    assert!(plan.layers.len() <= MAX_LAYERS);
    let eye_to_world = view.inverse();
    let mut bytes: Vec<u8> = Vec::new();
    let f32s = |m: DMat4| m.to_cols_array().map(|v| v as f32);
    bytes.extend_from_slice(bytemuck::cast_slice(&f32s(eye_to_world)));
    let mut light_layers = [[0i32; 4]; crate::light::MAX_LIGHTS];
    for ((slot, layers), rays) in light_layers
        .iter_mut()
        .zip(&plan.light_layers)
        .zip(&plan.light_rays)
    {
        *slot = [
            layers.0 as i32,
            layers.1 as i32,
            rays.0 as i32,
            rays.1 as i32,
        ];
    }
    bytes.extend_from_slice(bytemuck::cast_slice(&light_layers));
    let mut layers = [GpuShadowLayer::zeroed(); MAX_LAYERS];
    for (slot, l) in layers.iter_mut().zip(&plan.layers) {
        *slot = GpuShadowLayer {
            eye_to_clip: f32s(l.world_to_clip * eye_to_world),
            info: [
                l.texel as f32,
                if l.perspective { 1.0 } else { 0.0 },
                l.near as f32,
                l.far as f32,
            ],
        };
    }
    bytes.extend_from_slice(bytemuck::cast_slice(&layers));
    let casters: Vec<GpuShadowCaster> = plan
        .rays
        .iter()
        .map(|r| {
            let (cull, reach) = match r.cone {
                Some((axis, cos, reach)) => (view.transform_vector3(axis).extend(cos), reach),
                None => (view.transform_point3(r.centre).extend(r.radius), 0.0),
            };
            GpuShadowCaster {
                eye_to_object: f32s(r.world_to_object * eye_to_world),
                cull: cull.to_array().map(|v| v as f32),
                info: [r.shape as u32 as f32, r.object as f32, reach as f32, 0.0],
            }
        })
        .collect();
    assert!(casters.len() <= MAX_RAY_TESTS);
    bytes.extend_from_slice(bytemuck::cast_slice(&casters));
    bytes.resize(GPU_BYTES, 0);
    bytes
}

use bytemuck::Zeroable as _;
