//! Reflection and refraction on the GPU (the lecture's "Advanced Shading"), by three methods
//! (`[lighting] reflection_method`, `Method`):
//! - `ray-cast`: a fragment of a reflecting or refracting material traces
//!   its mirror and refracted rays against the exact shapes of the scene's
//!   objects, which must all be built-in spheres and planes (not
//!   subdivided), and lights the nearest hit with that object's material,
//!   as `reference::optics` and the analytic reference do in f64
//!   (`glsl/optics.glsl`);
//! - `cube-map`: the scene is rendered (lit, nothing reflecting) in six
//!   90-degree views from the reflector's centre, and the rays look up what
//!   they see there by direction: what a ray from the surface would meet is
//!   taken to be what the ray from the centre meets (the method's parallax
//!   error, which grows as neighbours come close);
//! - `planar`: for a built-in plane, the scene rendered from the camera
//!   mirrored in it is exactly what its mirror rays see, pixel for pixel,
//!   and the scene rendered without it what its refracted rays see (a thin
//!   sheet lets them through as they came).
//!
//! `views_of` lists the views a scene needs (the frame plan keeps them);
//! `Renderer::prepare_plan` renders them
//! and `ViewImages` packs them for the GPU.

use glam::{DMat4, DVec3};

use crate::error::{Error, Result};
use crate::mesh::Mesh;
use crate::scene::camera::{Camera, Lens};
use crate::scene::schema::ReflectionMethod;
use crate::scene::{ColorSpace, MeshSource, Object, OutputFormat, Scene, SpecularModel};

pub use crate::scene::MAX_TRACED;

/// Bytes of the `Traced` uniforms: the environment and its image's size,
/// then `MAX_TRACED` objects of 144 bytes.
pub const GPU_BYTES: usize = 32 + 144 * MAX_TRACED;

/// Whether some object reflects or refracts.
pub fn any(scene: &Scene) -> bool {
    scene.objects.iter().any(Object::optical)
}

/// How a reflecting or refracting object's rays find what they see.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    RayCast,
    CubeMap,
    Planar,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::RayCast => "ray-cast",
            Method::CubeMap => "cube-map",
            Method::Planar => "planar",
        }
    }
}

/// Each object's method (none where it neither reflects nor refracts).
/// `auto` mirrors planes by the planar method (exact; measured a little
/// cheaper than casting the rays), ray-casts the rest where every object is
/// an exact shape (exact, and no views to render) and cube-maps them
/// otherwise.
pub fn methods(scene: &Scene) -> Vec<Option<Method>> {
    let rays = scene.objects.len() <= MAX_TRACED && scene.objects.iter().all(Object::traceable);
    scene
        .objects
        .iter()
        .map(|o| {
            o.optical().then(|| match scene.lighting.reflection_method {
                ReflectionMethod::RayCast => Method::RayCast,
                ReflectionMethod::CubeMap => Method::CubeMap,
                // A mesh file's mirror that is no plane (`check` refuses it).
                ReflectionMethod::Planar if !o.flat() => Method::CubeMap,
                ReflectionMethod::Planar => Method::Planar,
                ReflectionMethod::Auto if o.flat() => Method::Planar,
                ReflectionMethod::Auto if rays => Method::RayCast,
                ReflectionMethod::Auto => Method::CubeMap,
            })
        })
        .collect()
}

/// Why a reflecting or refracting object of `scene` takes `method`, as
/// `--explain` says it.
pub fn why(scene: &Scene, method: Method) -> String {
    match (scene.lighting.reflection_method, method) {
        (ReflectionMethod::Auto, Method::RayCast) => {
            "auto: every object is a built-in sphere or plane, so its rays are traced exactly"
                .to_string()
        }
        (ReflectionMethod::Auto, Method::Planar) => {
            "auto: a plane's mirror view is exact, and cheaper than casting its rays".to_string()
        }
        (ReflectionMethod::Auto, _) => format!(
            "auto: {}, and this is not a plane: six views of {1} x {1} texels from its centre",
            not_traced(scene),
            scene.lighting.cube_map
        ),
        _ => "as [lighting] reflection_method says".to_string(),
    }
}

/// Why `auto` casts no rays in `scene`.
fn not_traced(scene: &Scene) -> String {
    match scene.objects.iter().position(|o| !o.traceable()) {
        Some(i) => format!(
            "object {} is {}, not a built-in sphere or plane",
            i + 1,
            scene.objects[i].mesh.describe()
        ),
        None => format!("rays are cast among at most {MAX_TRACED} objects"),
    }
}

/// Refuses a scene whose reflection method cannot serve its objects, as
/// `Scene::parse` does, again once a mesh file's own materials may have made
/// more objects reflect (`scene::check_reflection_method`): located at the
/// object. (`auto` ray-casts only where it can.)
pub fn check(scene: &Scene) -> Result<()> {
    crate::scene::check_reflection_method(scene.lighting.reflection_method, &scene.objects)
        .map_err(|(i, message)| Error::input(scene.objects[i].at.clone(), message))
}

/// The environment image `glsl/optics.glsl` reads, where a scene reflects
/// or refracts: width, height and RGBA texels (none: empty).
pub fn environment_texels(scene: &Scene) -> (u32, u32, &[u8]) {
    match &scene.environment_image {
        Some(image) if any(scene) => (image.width, image.height, &image.rgba),
        _ => (0, 0, &[]),
    }
}

/// `Traced` of `glsl/optics.glsl`, std140.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuTraced {
    eye_to_object: [f32; 16],
    ambient: [f32; 4],
    diffuse: [f32; 4],
    specular: [f32; 4],
    emission: [f32; 4],
    lights: [u32; 4],
}

/// The `Traced` uniforms for the camera's `view`: the environment, and per
/// object its eye-to-object matrix, material, shape and lights.
pub fn gpu_bytes(scene: &Scene, view: &DMat4) -> Vec<u8> {
    let env = scene.environment;
    let mut bytes = Vec::with_capacity(GPU_BYTES);
    let count = scene.objects.len().min(MAX_TRACED);
    bytes.extend_from_slice(bytemuck::cast_slice(&[
        env.x as f32,
        env.y as f32,
        env.z as f32,
        count as f32,
    ]));
    let (w, h) = scene
        .environment_image
        .as_ref()
        .map_or((0, 0), |i| (i.width, i.height));
    bytes.extend_from_slice(bytemuck::cast_slice(&[w, h, u32::from(w > 0), 0]));
    // Objects drawn into different viewports are different pictures (the
    // gallery's cells): a ray sees only those of its own.
    let mut viewports: Vec<Option<[u32; 4]>> = Vec::new();
    for o in scene.objects.iter().take(MAX_TRACED) {
        let group = viewports
            .iter()
            .position(|v| *v == o.viewport)
            .unwrap_or_else(|| {
                viewports.push(o.viewport);
                viewports.len() - 1
            });
        let m = &o.material;
        let v = |c: glam::DVec3, w: f32| [c.x as f32, c.y as f32, c.z as f32, w];
        // The shape exit rays and traced rays take: 0 a sphere, 1 a plane,
        // 2 any other mesh (cube-mapped, refracted at its surface only).
        let shape = match o.mesh {
            MeshSource::Sphere { .. } => 0.0,
            MeshSource::Plane { .. } => 1.0,
            _ => 2.0,
        };
        let lights = o.light_range(scene.lights.len());
        let traced = GpuTraced {
            eye_to_object: (*view * o.transform)
                .inverse()
                .to_cols_array()
                .map(|x| x as f32),
            ambient: v(m.ambient, m.shininess as f32),
            diffuse: v(m.diffuse, shape),
            specular: v(
                m.specular,
                if o.model == SpecularModel::Phong {
                    1.0
                } else {
                    0.0
                },
            ),
            emission: v(m.emission, if o.receive_shadows { 1.0 } else { 0.0 }),
            lights: [lights.start as u32, lights.len() as u32, group as u32, 0],
        };
        bytes.extend_from_slice(bytemuck::bytes_of(&traced));
    }
    bytes.resize(GPU_BYTES, 0);
    bytes
}

/// The six faces of a cube map, as `glsl/optics.glsl` `CUBE_FACES` has
/// them: each face's forward and up direction in world space (its right is
/// forward x up). Face i covers the directions whose largest component is
/// along axis i / 2, positive for even i.
pub const CUBE_FACES: [([f64; 3], [f64; 3]); 6] = [
    ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
    ([-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
    ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
    ([0.0, -1.0, 0.0], [0.0, 0.0, -1.0]),
    ([0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
    ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
];

/// What one rendered view is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewKind {
    /// Face `0..6` of the cube map of the reflector.
    Face(usize),
    /// What a planar reflector's mirror rays see: the scene from the camera
    /// mirrored in its plane (the image is that view flipped left to right).
    Mirror,
    /// What a planar sheet's refracted rays see: the scene without it.
    Through,
}

/// A view to render for a reflector: its own scene (nothing in it reflects
/// or refracts: one bounce) and which of the scene's objects it keeps.
#[derive(Debug, Clone)]
pub struct View {
    pub object: usize,
    pub kind: ViewKind,
    pub scene: Scene,
    pub kept: Vec<usize>,
    /// Its layer in `ViewImages`' cube faces or planar views.
    pub layer: usize,
}

impl View {
    /// The meshes of the view's objects.
    pub fn meshes(&self, meshes: &[Mesh]) -> Vec<Mesh> {
        self.kept.iter().map(|&i| meshes[i].clone()).collect()
    }
}

/// The views a scene's cube-mapped and planar reflectors need, given each
/// object's method (`methods`), in the order `codes_of` numbers them: six
/// faces per cube-mapped object, then a mirror and a through view per
/// planar one (each only where its share is not zero; a skipped view's
/// layer is left clear).
pub fn views_of(scene: &Scene, meshes: &[Mesh], methods: &[Option<Method>]) -> Vec<View> {
    let mut views = Vec::new();
    for (k, method) in methods.iter().enumerate() {
        if *method != Some(Method::CubeMap) {
            continue;
        }
        let (centre, radius) = bounds(&scene.objects[k], &meshes[k]);
        for (face, (f, up)) in CUBE_FACES.iter().enumerate() {
            // The reflector stays in its views, unseen: it casts shadows there.
            let near = (radius * 0.01).max(1e-6);
            let far = near + 2.0 * scene_extent(scene, meshes, centre);
            let camera = Camera {
                eye: centre,
                target: centre + DVec3::from(*f),
                up: DVec3::from(*up),
                lens: Lens::Perspective { fov_y: 90.0 },
                near,
                far,
                aspect: 1.0,
                clip: None,
            };
            let kept = same_picture(scene, k);
            let size = scene.lighting.cube_map;
            views.push(view_of(
                scene,
                k,
                ViewKind::Face(face),
                camera,
                kept,
                (size, size),
            ));
        }
    }
    for (k, method) in methods.iter().enumerate() {
        if *method != Some(Method::Planar) {
            continue;
        }
        let o = &scene.objects[k];
        let size = (scene.output.width, scene.output.height);
        if o.material.reflect > 0.0 {
            let (point, normal) = plane_of(o);
            let m = DMat4::from_cols_array(&reflection(point, normal));
            let c = &scene.camera;
            let side = (c.eye - point).dot(normal).signum();
            let camera = Camera {
                eye: m.transform_point3(c.eye),
                target: m.transform_point3(c.target),
                up: m.transform_vector3(c.up),
                // What lies behind the mirror is not in it.
                clip: Some((normal * side).extend(-(normal * side).dot(point))),
                // A reflected path is longer than a direct one, and the
                // oblique near plane tilts the far one: reach the whole scene.
                far: c
                    .far
                    .max(2.0 * scene_extent(scene, meshes, m.transform_point3(c.eye))),
                ..*c
            };
            // Every object stays (what lies behind the mirror is clipped,
            // and still casts its shadows).
            let kept = same_picture(scene, k);
            views.push(view_of(scene, k, ViewKind::Mirror, camera, kept, size));
        }
        if o.material.refract > 0.0 {
            let kept = same_picture(scene, k);
            views.push(view_of(
                scene,
                k,
                ViewKind::Through,
                scene.camera,
                kept,
                size,
            ));
        }
    }
    // Each view's layer, as `codes_of` numbers its object's.
    let codes = codes_of(methods);
    for v in &mut views {
        let code = codes[v.object];
        v.layer = match v.kind {
            ViewKind::Face(f) => 6 * (code as usize - 1) + f,
            ViewKind::Mirror => 2 * (-code as usize - 1),
            ViewKind::Through => 2 * (-code as usize - 1) + 1,
        };
    }
    views
}

/// The scene's objects drawn in object `k`'s picture (its viewport), `k`
/// among them (unseen in its own views, but casting its shadows there).
fn same_picture(scene: &Scene, k: usize) -> Vec<usize> {
    (0..scene.objects.len())
        .filter(|&i| scene.objects[i].viewport == scene.objects[k].viewport)
        .collect()
}

/// A view's scene: `kept` objects (`k` unseen), nothing reflecting or refracting,
/// linear 16-bit colour with coverage as alpha, one sample, no dither.
fn view_of(
    scene: &Scene,
    k: usize,
    kind: ViewKind,
    camera: Camera,
    kept: Vec<usize>,
    (width, height): (u32, u32),
) -> View {
    let mut s = scene.clone();
    s.camera = camera;
    s.fit_camera = false;
    s.objects = kept.iter().map(|&i| scene.objects[i].clone()).collect();
    for (o, &i) in s.objects.iter_mut().zip(&kept) {
        o.visible = i != k;
        // The mirror's clip plane may cut a ray-cast sphere's bounding
        // polyhedron: its back faces then find the sphere's front.
        if kind == ViewKind::Mirror && o.surface == crate::scene::Surface::RayCast {
            o.cull = crate::scene::Cull::None;
        }
        o.material.reflect = 0.0;
        o.material.refract = 0.0;
        // A planar view covers the whole frame, mirrored left to right for a
        // mirror: a cell's picture lands where its flip reads it.
        if let Some([x, y, w, h]) = o.viewport {
            o.viewport = match kind {
                ViewKind::Mirror => Some([scene.output.width - x - w, y, w, h]),
                ViewKind::Through => Some([x, y, w, h]),
                ViewKind::Face(_) => None,
            };
        }
    }
    s.output.width = width;
    s.output.height = height;
    s.output.samples = 1;
    s.output.alpha = true;
    s.output.dither = false;
    s.output.format = OutputFormat::Rgba16;
    s.output.color_space = ColorSpace::Linear;
    s.output.background = DVec3::ZERO;
    s.lighting.shadow_map_auto = false;
    s.lighting.floor = false;
    View {
        object: k,
        kind,
        scene: s,
        kept,
        // Set once every view is listed (`views`).
        layer: 0,
    }
}

/// An object's bounding sphere in world space: the centre of its vertices'
/// box and the farthest vertex from it.
pub fn bounds(o: &Object, mesh: &Mesh) -> (DVec3, f64) {
    let points: Vec<DVec3> = mesh
        .positions
        .iter()
        .map(|p| o.transform.transform_point3(*p))
        .collect();
    let lo = points.iter().fold(DVec3::INFINITY, |a, p| a.min(*p));
    let hi = points.iter().fold(DVec3::NEG_INFINITY, |a, p| a.max(*p));
    if points.is_empty() {
        return (o.transform.transform_point3(DVec3::ZERO), 0.0);
    }
    let centre = (lo + hi) / 2.0;
    let radius = points
        .iter()
        .map(|p| p.distance(centre))
        .fold(0.0, f64::max);
    (centre, radius)
}

/// How far the scene reaches from `centre`: the farthest object bound, and
/// the camera.
fn scene_extent(scene: &Scene, meshes: &[Mesh], centre: DVec3) -> f64 {
    scene
        .objects
        .iter()
        .zip(meshes)
        .map(|(o, m)| {
            let (c, r) = bounds(o, m);
            c.distance(centre) + r
        })
        .fold(scene.camera.eye.distance(centre), f64::max)
        .max(1e-3)
}

/// A built-in plane's point and unit normal in world space (object space:
/// y = 0, normal +y).
fn plane_of(o: &Object) -> (DVec3, DVec3) {
    let point = o.transform.transform_point3(DVec3::ZERO);
    let normal = o
        .transform
        .inverse()
        .transpose()
        .transform_vector3(DVec3::Y)
        .normalize_or_zero();
    (point, normal)
}

/// The reflection in the plane through `point` with unit `normal`, as a
/// column-major 4x4 matrix.
fn reflection(point: DVec3, n: DVec3) -> [f64; 16] {
    let d = -n.dot(point);
    [
        1.0 - 2.0 * n.x * n.x,
        -2.0 * n.x * n.y,
        -2.0 * n.x * n.z,
        0.0,
        -2.0 * n.y * n.x,
        1.0 - 2.0 * n.y * n.y,
        -2.0 * n.y * n.z,
        0.0,
        -2.0 * n.z * n.x,
        -2.0 * n.z * n.y,
        1.0 - 2.0 * n.z * n.z,
        0.0,
        -2.0 * d * n.x,
        -2.0 * d * n.y,
        -2.0 * d * n.z,
        1.0,
    ]
}

/// Each object's entry in `GpuDraw::optics`'s w (`glsl/optics.glsl`):
/// 0 ray-cast (or nothing), 1 + slot for the cube map of layers 6 slot ..,
/// -(1 + slot) for the planar views of layers 2 slot (mirror) and 2 slot + 1
/// (through), from each object's method (`methods`).
pub fn codes_of(methods: &[Option<Method>]) -> Vec<f32> {
    let (mut cubes, mut planes) = (0.0, 0.0);
    let mut codes = vec![0.0; methods.len()];
    for (code, m) in codes.iter_mut().zip(methods) {
        if *m == Some(Method::CubeMap) {
            cubes += 1.0;
            *code = cubes;
        }
    }
    for (code, m) in codes.iter_mut().zip(methods) {
        if *m == Some(Method::Planar) {
            planes += 1.0;
            *code = -planes;
        }
    }
    codes
}

/// Rendered views packed for the GPU: the cube faces as one layered image
/// (6 layers a cube-mapped object) and the planar views as another (2 a
/// planar object), RGBA16 with premultiplied coverage in alpha, so that a
/// ray that meets nothing there sees the environment.
#[derive(Debug, Clone, Default)]
pub struct ViewImages {
    pub cube_size: u32,
    pub cube_layers: u32,
    pub cube: Vec<u16>,
    pub planar_size: (u32, u32),
    pub planar_layers: u32,
    pub planar: Vec<u16>,
}

impl ViewImages {
    /// Bytes the packed views of `scene` take (held on the host while they
    /// are packed, then uploaded), with the counts of cube-mapped and planar
    /// objects.
    /// `bytes_for`, given each object's method (`methods`).
    pub fn bytes_of(scene: &Scene, methods: &[Option<Method>]) -> (u64, usize, usize) {
        let count = |m| methods.iter().filter(|x| **x == Some(m)).count();
        let (cubes, planes) = (count(Method::CubeMap), count(Method::Planar));
        let size = u64::from(scene.lighting.cube_map);
        let pixels = u64::from(scene.output.width) * u64::from(scene.output.height);
        let bytes = 8 * (6 * cubes as u64 * size * size + 2 * planes as u64 * pixels);
        (bytes, cubes, planes)
    }

    /// Room for the views `scene` needs (its objects' `methods`), every
    /// layer clear.
    pub fn new(scene: &Scene, methods: &[Option<Method>]) -> ViewImages {
        let (_, cubes, planes) = Self::bytes_of(scene, methods);
        let (cubes, planes) = (cubes as u32, planes as u32);
        let size = scene.lighting.cube_map;
        let (w, h) = (scene.output.width, scene.output.height);
        ViewImages {
            cube_size: size,
            cube_layers: 6 * cubes,
            cube: vec![0; size as usize * size as usize * 4 * 6 * cubes as usize],
            planar_size: (w, h),
            planar_layers: 2 * planes,
            planar: vec![0; (w as usize) * (h as usize) * 4 * 2 * planes as usize],
        }
    }

    /// Stores `view`'s image (straight RGBA16, alpha coverage) in its
    /// layer, premultiplied.
    pub fn store(&mut self, view: &View, rgba16: &[u16]) {
        let (target, layer) = match view.kind {
            ViewKind::Face(_) => (&mut self.cube, view.layer),
            ViewKind::Mirror | ViewKind::Through => (&mut self.planar, view.layer),
        };
        let len = rgba16.len();
        let out = &mut target[layer * len..(layer + 1) * len];
        for (o, p) in out.chunks_exact_mut(4).zip(rgba16.chunks_exact(4)) {
            let a = u32::from(p[3]);
            for c in 0..3 {
                o[c] = ((u32::from(p[c]) * a + 32767) / 65535) as u16;
            }
            o[3] = p[3];
        }
    }
}
