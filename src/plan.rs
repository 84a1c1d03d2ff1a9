//! One frame's plan: every decision a frame needs and every check a scene
//! must pass, taken once, on the CPU, before anything touches a device.
//!
//! `plan(scene, meshes, limits)` decides each object's surface, shading,
//! pipeline, culling and shadow casting, each light's shadow method and
//! layers, each reflector's method and views, the passes and their order,
//! and the memory they take against the device's budget; it refuses a scene
//! that cannot be drawn, with the error located where the scene says so.
//! It knows no Vulkan: `Limits` is what it needs of a device, as plain
//! numbers. `Renderer::prepare_plan` executes a plan (renders the views it
//! lists, uploads what it draws, records its passes).
//!
//! Levels of detail are chosen before meshes are built (`quality::resolve`
//! writes them into the scene's objects); the plan records them.
//!
//! What depends on the camera (the matrices, the eye-space lights, whether
//! a ray-cast sphere's bound crosses the depth range) is kept apart in `ViewPlan`: `FramePlan::move_to` re-plans only
//! that, in time linear in the objects, for a turntable, `--watch` or a
//! live window.

use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};

use glam::DVec3;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::light::{EyeLight, LightKind};
use crate::mesh::{LeftOut, Mesh};
use crate::optics::{Method, View};
use crate::scene::camera::{Camera, Lens, Transforms};
use crate::scene::schema::ShadowFilter;
use crate::scene::{Interpolation, OutputFormat, Scene, Shading, SpecularModel, Surface};
use crate::shadows;

mod explain;
#[cfg(test)]
mod tests;

pub use explain::Explained;

/// What a plan needs to know of a device.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Most pixels an image or framebuffer has a side.
    pub max_image_side: u32,
    /// Most layers an image has.
    pub max_image_layers: u32,
    /// The largest device-local heap, in bytes.
    pub device_local_bytes: u64,
    /// The sub-pixel precision in bits where a single-sampled pixel's
    /// sample is at its centre (`None` where it may not be).
    pub centre_sampled_precision: Option<u32>,
    /// Per `OutputFormat::ALL`: whether the device renders to the format,
    /// and with which sample counts.
    pub formats: [FormatSupport; 4],
}

/// How a device renders to one format.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FormatSupport {
    /// It is a colour attachment (and a transfer source) with optimal tiling.
    pub renders: bool,
    /// Sample counts it renders with, a bit each (1, 2, 4, 8).
    pub samples: u32,
}

impl Limits {
    fn support(&self, format: OutputFormat) -> FormatSupport {
        let i = OutputFormat::ALL
            .iter()
            .position(|f| *f == format)
            .expect("every format is in ALL");
        self.formats[i]
    }

    /// Lavapipe's (Mesa 22.3, 8 GiB of memory): for tests and benchmarks
    /// that plan without a device.
    pub fn lavapipe() -> Limits {
        let all = FormatSupport {
            renders: true,
            samples: 1 | 4,
        };
        Limits {
            max_image_side: 16384,
            max_image_layers: 2048,
            device_local_bytes: 8 << 30,
            centre_sampled_precision: Some(8),
            formats: [all; 4],
        }
    }
}

/// The 16-bit target a format the device cannot render (or a frame the
/// host finishes) is drawn to.
pub const HOST_TARGET: OutputFormat = OutputFormat::Rgba16;

/// The most bytes a frame's reflection views may take (they are packed on
/// the host, then uploaded): 1 GiB, 21 cube maps of 1024 texels.
pub const MAX_VIEW_BYTES: u64 = 1 << 30;

/// The most triangles a frame's reflection views may draw together:
/// sixteen frames of the largest scene (`mesh::budget::MAX_TRIANGLES`),
/// about half a minute on lavapipe.
pub const MAX_VIEW_TRIANGLES: u64 = 16 * crate::mesh::budget::MAX_TRIANGLES;

/// Every frame plan's number, so a camera checked for one plan is not used
/// with another.
static NEXT_PLAN: AtomicU64 = AtomicU64::new(1);

/// Everything a frame needs, decided.
#[derive(Debug, Clone)]
pub struct FramePlan {
    id: u64,
    /// The scene as drawn: its shadow maps' size settled where they are
    /// fitted, and host culling off where casters draw every face into maps.
    pub scene: Scene,
    /// Planned for several cameras (`plan_views`): lights are uniforms, and
    /// nothing is left out on the host for one camera.
    pub for_views: bool,
    /// The format drawn to: the scene's own, or `HOST_TARGET`.
    pub target: OutputFormat,
    /// The target is the scene's own format (no quantising on the host).
    pub on_device: bool,
    /// `quality = "auto"` sizes the maps by measuring (`Renderer::plan`
    /// renders the frame at each size and plans again with the one chosen).
    pub fit_shadow_map: bool,
    /// The maps' size was measured so (`Renderer::plan`).
    pub shadow_map_fitted: bool,
    pub objects: Vec<ObjectPlan>,
    pub lights: Vec<LightPlan>,
    /// The shadow maps' layers and the ray tests, world space.
    pub shadows: shadows::Plan,
    /// The views cube-mapped and planar reflectors look their rays up in,
    /// in the order their codes number them.
    pub views: Vec<View>,
    pub passes: Vec<Pass>,
    pub memory: Memory,
    /// Each mesh's box in object space, for the camera checks.
    pub boxes: Vec<Option<(DVec3, DVec3)>>,
    /// What depends on the camera.
    pub view: ViewPlan,
    /// The texture maps objects are drawn with, each once.
    pub textures: Vec<crate::texture::Texture>,
}

/// How one object is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectPlan {
    pub surface: Surface,
    pub shading: Shading,
    pub interpolation: Interpolation,
    pub model: SpecularModel,
    /// The scene's lights it is lit by.
    pub lights: Range<usize>,
    /// Its pipeline compiles in its lights' count and kinds (else the
    /// general pipeline reads them all from uniforms).
    pub specialized: bool,
    /// Its one light's values are compiled in as constants.
    pub constant_light: bool,
    /// The GPU culls its back faces.
    pub cull_back: bool,
    /// Why it is culled so (`cull = "auto"`: the mesh is closed or not).
    pub cull_auto: Option<bool>,
    /// What the host leaves out of its index range for this camera (none:
    /// every triangle is sent).
    pub left_out: Option<LeftOut>,
    /// The shadow it casts.
    pub caster: Caster,
    /// Shadows fall on it.
    pub receives_shadows: bool,
    /// How its mirror and refracted rays find what they see.
    pub optics: Option<Method>,
    /// Its entry in the draw's optics constants (`optics::codes_of`).
    pub optics_code: f32,
    /// It refracts (its pipeline compiles the refracted ray in).
    pub refracts: bool,
    /// It is drawn (a reflector unseen in its own cube map only casts shadows).
    pub visible: bool,
    /// Its diffuse, specular and emission maps: which of `FramePlan::textures`.
    pub textures: [Option<u32>; 3],
    /// Its mesh's vertex colours replace its ambient and diffuse.
    pub vertex_colors: bool,
}

/// How an object casts its shadow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Caster {
    None,
    /// Shadow rays meet its exact shape.
    Ray,
    /// It is drawn into the map layers of the mask (a bit each).
    Map {
        layers: u128,
    },
    /// A ray-cast sphere: a fine sphere mesh is drawn into the layers.
    MappedSphere {
        layers: u128,
    },
}

/// How one light's shadows are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LightPlan {
    pub casts: bool,
    /// Round spheres' ray tests compiled into the pipelines.
    pub compiled_rays: u32,
    /// Ray tests read from uniforms.
    pub read_rays: u32,
    /// Its shadow-map layers (first, count).
    pub layers: (u32, u32),
}

/// What a frame does, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "pass", rename_all = "kebab-case")]
pub enum Pass {
    /// Frames of their own, before the frame: cube faces and planar views.
    ReflectionViews { cube_faces: u32, planar: u32 },
    /// Casters into the shadow maps' layers.
    ShadowMaps { layers: u32, size: u32 },
    /// The scene's draws into the target.
    Scene { draws: u32, samples: u32 },
    /// On the host: the environment laid in where nothing was drawn.
    Backdrop,
    /// On the host: the 16-bit target quantised to the scene's format.
    Quantize { dither: bool },
}

/// Device memory a frame takes, in bytes, against the budget.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Memory {
    pub geometry: u64,
    pub images: u64,
    pub views: u64,
    pub shadow_maps: u64,
    /// Half the device's local memory.
    pub budget: u64,
}

/// What depends on the camera.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewPlan {
    /// Each object's matrices.
    pub transforms: Vec<Transforms>,
    /// Every light in eye space.
    pub eye_lights: Vec<EyeLight>,
    /// Per object: a ray-cast sphere whose bound crosses the near or far
    /// plane (its pipeline finds the back of the sphere too).
    pub ray_cast_back: Vec<bool>,
}

/// A camera the plan has checked (reach, 32-bit fit): only such a camera
/// moves a prepared frame (`FramePlan::move_to`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckedCamera {
    camera: Camera,
    plan: u64,
}

impl CheckedCamera {
    pub fn camera(&self) -> &Camera {
        &self.camera
    }
}

/// Plans `scene`, whose objects' meshes are `meshes`, for a device of
/// `limits`: every check a scene must pass, then every decision.
pub fn plan(scene: &Scene, meshes: &[Mesh], limits: &Limits) -> Result<FramePlan> {
    assert_eq!(scene.objects.len(), meshes.len(), "one mesh per object");
    let by_rays = shadows::by_rays(scene);
    let casting = scene.lights.iter().any(|l| l.shadow);
    let maps = casting
        && scene
            .objects
            .iter()
            .zip(&by_rays)
            .any(|(o, rays)| o.cast_shadows && !rays);
    // With maps, casters draw every face into them: none is left out on
    // the host for the camera.
    let mut scene = scene.clone();
    if maps {
        scene.lighting.cull_on_host = false;
    }
    let (textures, chosen) = textures_of(&mut scene, meshes);
    let scene = scene;
    check_shadow_receivers(&scene)?;
    let boxes = crate::mesh::boxes(meshes);
    crate::mesh::check_eye_reach(&scene, &boxes, "the scene's camera")?;
    crate::optics::check(&scene)?;
    check_image_sizes(&scene, limits)?;
    let methods = crate::optics::methods(&scene);
    let shadow_plan = if casting {
        shadows::plan_with(&scene, meshes, &by_rays, maps)
    } else {
        shadows::Plan::default()
    };
    // Maps still to be fitted are checked at the smallest size the fit
    // tries; each size it tries is planned, and checked, again.
    let fit_shadow_map = scene.lighting.shadow_map_auto && maps;
    let mut checked = shadow_plan.clone();
    if fit_shadow_map {
        checked.size = checked.size.min(crate::shadows::AUTO_MIN_SIZE);
    }
    let memory = memory(&scene, meshes, &methods, &checked, &textures, limits)?;
    let (target, on_device) = target_for(&scene, limits)?;
    let codes = crate::optics::codes_of(&methods);
    let views = crate::optics::views_of(&scene, meshes, &methods);
    let view = view_plan(&scene);
    let objects = (0..scene.objects.len())
        .map(|i| {
            let decided = Decided {
                by_ray: by_rays[i],
                optics: methods[i],
                code: codes[i],
            };
            ObjectPlan {
                textures: chosen[i],
                ..object_plan(&scene, meshes, &boxes, i, decided, &shadow_plan, limits)
            }
        })
        .collect();
    let lights = light_plans(&scene, &shadow_plan);
    let mut plan = FramePlan {
        id: NEXT_PLAN.fetch_add(1, Ordering::Relaxed),
        fit_shadow_map,
        shadow_map_fitted: false,
        for_views: false,
        target,
        on_device,
        objects,
        lights,
        shadows: shadow_plan,
        views,
        passes: Vec::new(),
        memory,
        boxes,
        view,
        scene,
        textures,
    };
    plan.passes = passes(&plan);
    Ok(plan)
}

/// Plans `scene` to be seen from several cameras (`FramePlan::move_to`):
/// back faces are culled by the GPU rather than left out on the host, and
/// lights are uniforms rather than pipeline constants, since both depend on
/// the camera. A planar reflector's views follow the camera, so a scene
/// with one is refused.
pub fn plan_views(scene: &Scene, meshes: &[Mesh], limits: &Limits) -> Result<FramePlan> {
    let mut s = scene.clone();
    s.lighting.cull_on_host = false;
    s.lighting.constant_lights = false;
    if follows_camera(&s) {
        return Err(Error::Usage(format!(
            "{}: a planar reflector's views follow the camera, so a scene with one cannot be \
             prepared once for several cameras: prepare it for each, or set [lighting] \
             reflection_method = \"cube-map\"",
            s.path.display()
        )));
    }
    let mut plan = plan(&s, meshes, limits)?;
    plan.for_views = true;
    Ok(plan)
}

/// Whether a scene's views follow the camera (a planar reflector mirrors
/// it), so that it is planned anew for each camera, never for several.
pub fn follows_camera(scene: &Scene) -> bool {
    crate::optics::methods(scene).contains(&Some(Method::Planar))
}

impl FramePlan {
    /// This plan with shadow maps `size` texels a side, no longer fitted:
    /// planned again, since the maps' memory changes.
    pub fn with_shadow_map(
        &self,
        size: u32,
        meshes: &[Mesh],
        limits: &Limits,
    ) -> Result<FramePlan> {
        let mut s = self.scene.clone();
        s.lighting.shadow_map = size;
        s.lighting.shadow_map_auto = false;
        let mut plan = plan(&s, meshes, limits)?;
        plan.for_views = self.for_views;
        Ok(plan)
    }

    /// Checks `camera` for this plan's scene (`camera_is` names it in an
    /// error): every object within the eye's reach, every value within the
    /// GPU's floats.
    pub fn check_camera(&self, camera: &Camera, camera_is: &str) -> Result<CheckedCamera> {
        crate::mesh::check_reach_from(&self.scene, camera, &self.boxes, camera_is)?;
        Ok(CheckedCamera {
            camera: *camera,
            plan: self.id,
        })
    }

    /// Moves the plan to `camera`, re-planning only what depends on it.
    /// Only for a plan made for several cameras (`plan_views`): one made for
    /// a camera has taken decisions (host culling, constant lights, planar
    /// views) that a new camera would change.
    pub fn move_to(&mut self, camera: &CheckedCamera) -> Result<()> {
        if camera.plan != self.id {
            return Err(Error::Misuse(
                "this camera was checked for another frame plan; check it with the plan it moves"
                    .into(),
            ));
        }
        if !self.for_views {
            return Err(Error::Misuse(
                "only a plan for several cameras (plan_views) can be moved; plan the scene again"
                    .into(),
            ));
        }
        self.scene.camera = camera.camera;
        self.view = view_plan(&self.scene);
        Ok(())
    }

    /// What `--explain` prints, and `--explain --json` gives.
    pub fn explain(&self, meshes: &[Mesh]) -> Explained {
        explain::explain(self, meshes)
    }

    /// The scene pass's draws: one for each visible object.
    pub fn draws(&self) -> usize {
        self.objects.iter().filter(|o| o.visible).count()
    }
}

/// The decisions taken for the whole scene that an object's plan reads.
struct Decided {
    by_ray: bool,
    optics: Option<Method>,
    code: f32,
}

fn object_plan(
    scene: &Scene,
    meshes: &[Mesh],
    boxes: &[Option<(DVec3, DVec3)>],
    index: usize,
    decided: Decided,
    shadow_plan: &shadows::Plan,
    limits: &Limits,
) -> ObjectPlan {
    let object = &scene.objects[index];
    let mesh = &meshes[index];
    let lights = object.light_range(scene.lights.len());
    let specialized = scene.lighting.specialize;
    let cull_back = crate::mesh::culls_back(object, mesh);
    let left_out = (object.surface == Surface::Mesh && scene.lighting.cull_on_host).then(|| {
        let single = scene.output.samples == 1 && scene.lighting.coverless_on_host;
        LeftOut {
            back_faces: cull_back,
            coverless: limits.centre_sampled_precision.filter(|_| single),
        }
    });
    let mapped = !shadow_plan.layers.is_empty();
    let caster = if !object.cast_shadows || !scene.lights.iter().any(|l| l.shadow) {
        Caster::None
    } else if decided.by_ray {
        Caster::Ray
    } else if !mapped {
        Caster::None
    } else {
        // A ray-cast sphere casts with a sphere mesh of the unit sphere's box.
        let bounds = match object.surface {
            Surface::Mesh => boxes[index],
            Surface::RayCast => Some((-DVec3::ONE, DVec3::ONE)),
        };
        let (centre, radius) = crate::mesh::world_sphere(object, bounds);
        let layers = shadows::layers_seeing(shadow_plan, centre, radius);
        match object.surface {
            Surface::Mesh => Caster::Map { layers },
            Surface::RayCast => Caster::MappedSphere { layers },
        }
    };
    ObjectPlan {
        surface: object.surface,
        shading: object.shading,
        interpolation: match object.surface {
            Surface::RayCast => Interpolation::Perspective,
            Surface::Mesh => object.interpolation,
        },
        model: object.model,
        specialized,
        constant_light: specialized && scene.lighting.constant_lights && lights.len() == 1,
        lights,
        cull_back,
        cull_auto: (object.cull == crate::scene::Cull::Auto).then_some(mesh.closed),
        left_out,
        caster,
        receives_shadows: object.receive_shadows && shadow_plan.any(),
        optics: decided.optics,
        optics_code: decided.code,
        refracts: !specialized || object.material.refract > 0.0,
        visible: object.visible,
        // Set by `plan`, which numbers the frame's textures.
        textures: [None; 3],
        vertex_colors: object.vertex_colors && !mesh.colors.is_empty(),
    }
}

/// The frame's texture maps, each once, and each object's diffuse,
/// specular and emission maps among them: an object whose mesh has no
/// texture coordinates draws without its maps (said in the scene's
/// warnings).
fn textures_of(
    scene: &mut Scene,
    meshes: &[Mesh],
) -> (Vec<crate::texture::Texture>, Vec<[Option<u32>; 3]>) {
    let mut textures: Vec<crate::texture::Texture> = Vec::new();
    let mut warnings = Vec::new();
    let chosen = scene
        .objects
        .iter()
        .zip(meshes)
        .map(|(o, mesh)| {
            let maps = [&o.texture, &o.specular_texture, &o.emission_texture];
            maps.map(|t| {
                let t = t.as_ref()?;
                if mesh.uvs.is_empty() {
                    warnings.push(format!(
                        "{}: {} has no texture coordinates; drawn without its texture {}",
                        o.at,
                        o.mesh.describe(),
                        t.source
                    ));
                    return None;
                }
                let at = textures.iter().position(|k| k == t).unwrap_or_else(|| {
                    textures.push(t.clone());
                    textures.len() - 1
                });
                Some(at as u32)
            })
        })
        .collect();
    for w in warnings {
        if !scene.warnings.contains(&w) {
            scene.warnings.push(w);
        }
    }
    (textures, chosen)
}

/// Each light's shadow method, from the shadow plan.
fn light_plans(scene: &Scene, plan: &shadows::Plan) -> Vec<LightPlan> {
    scene
        .lights
        .iter()
        .enumerate()
        .map(|(i, l)| LightPlan {
            casts: l.shadow,
            compiled_rays: plan.spec.iter().filter(|r| r.light == i).count() as u32,
            read_rays: plan.light_rays.get(i).map_or(0, |r| r.1),
            layers: plan.light_layers.get(i).copied().unwrap_or_default(),
        })
        .collect()
}

/// What depends on `scene`'s camera.
fn view_plan(scene: &Scene) -> ViewPlan {
    ViewPlan {
        transforms: scene.objects.iter().map(|o| scene.transforms(o)).collect(),
        eye_lights: scene.eye_lights(),
        ray_cast_back: scene
            .objects
            .iter()
            .map(|o| {
                o.surface == Surface::RayCast
                    && !crate::mesh::sphere_bound_within_depth_range(scene, o)
            })
            .collect(),
    }
}

/// The frame's passes, in the order they run.
fn passes(plan: &FramePlan) -> Vec<Pass> {
    let mut passes = Vec::new();
    let count = |m| plan.objects.iter().filter(|o| o.optics == Some(m)).count() as u32;
    let (cubes, planes) = (count(Method::CubeMap), count(Method::Planar));
    if cubes + planes > 0 {
        passes.push(Pass::ReflectionViews {
            cube_faces: 6 * cubes,
            planar: plan.views.len() as u32 - 6 * cubes,
        });
    }
    if !plan.shadows.layers.is_empty() {
        passes.push(Pass::ShadowMaps {
            layers: plan.shadows.layers.len() as u32,
            size: plan.shadows.size,
        });
    }
    passes.push(Pass::Scene {
        draws: plan.draws() as u32,
        samples: plan.scene.output.samples,
    });
    if plan.scene.environment_background {
        passes.push(Pass::Backdrop);
    }
    if plan.target != plan.scene.output.format {
        passes.push(Pass::Quantize {
            dither: plan.scene.output.dither,
        });
    }
    passes
}

/// The colour target for a scene, and whether it is the scene's own
/// format: that format where the device renders to it, else 16 bits a
/// channel, quantised on the host by the same rule. With multisampling,
/// coverage is read from the resolved alpha, so a format without a full
/// alpha channel (rgb565, rgb5a1) renders to the 16-bit target too; a
/// backdrop is laid in on the host before the image is quantised.
fn target_for(scene: &Scene, limits: &Limits) -> Result<(OutputFormat, bool)> {
    let (format, samples) = (scene.output.format, scene.output.samples);
    let has_alpha = matches!(format, OutputFormat::Rgba8 | OutputFormat::Rgba16);
    let on_device = limits.support(format).renders
        && (samples == 1 || has_alpha)
        && !scene.environment_background;
    let target = if on_device { format } else { HOST_TARGET };
    if limits.support(target).samples & samples == 0 {
        return Err(Error::Usage(format!(
            "{}: samples = {samples}: this device cannot render {} with {samples} samples a pixel; use fewer",
            scene.path.display(),
            target.name()
        )));
    }
    Ok((target, on_device))
}

/// Refuses an image or environment larger than the device's images.
fn check_image_sizes(scene: &Scene, limits: &Limits) -> Result<()> {
    let limit = limits.max_image_side;
    let (w, h, _) = crate::optics::environment_texels(scene);
    if w > limit || h > limit {
        return Err(Error::Usage(format!(
            "{}: the environment image is {w}x{h}; this device's images are at most \
             {limit} a side: use a smaller image",
            scene.path.display()
        )));
    }
    let (width, height) = (scene.output.width, scene.output.height);
    if width > limit || height > limit {
        return Err(Error::input(
            scene.output.size_at.clone(),
            format!(
                "image size {width}x{height} exceeds this device's limit of {limit} pixels a side"
            ),
        ));
    }
    Ok(())
}

/// An object lit per vertex (flat, Gouraud) carries the direct terms of at
/// most four shadow-casting lights to its fragments (`glsl/interface.glsl`
/// SHADOW_SLOTS); one that would receive the shadows of more is refused.
fn check_shadow_receivers(scene: &Scene) -> Result<()> {
    for (i, o) in scene.objects.iter().enumerate() {
        let casting = scene.lights[o.light_range(scene.lights.len())]
            .iter()
            .filter(|l| l.shadow)
            .count();
        if o.receive_shadows && o.shading != Shading::Phong && casting > 4 {
            return Err(Error::input(
                o.at.clone(),
                format!(
                    "object {}: lit per vertex, it takes the shadows of at most 4 lights, not {casting}; \
                     give it shading = \"phong\" or receive_shadows = false",
                    i + 1
                ),
            ));
        }
    }
    Ok(())
}

/// The frame's device memory, refused where it would not fit in half the
/// device's local memory (or the views' layers in its images), before
/// anything is allocated.
fn memory(
    scene: &Scene,
    meshes: &[Mesh],
    methods: &[Option<Method>],
    shadow_plan: &shadows::Plan,
    textures: &[crate::texture::Texture],
    limits: &Limits,
) -> Result<Memory> {
    let vertices: u64 = meshes.iter().map(|m| m.positions.len() as u64).sum();
    let indices: u64 = meshes.iter().map(|m| m.indices.len() as u64).sum();
    // Texture maps count with the geometry: both are the scene's content.
    let texels: u64 = textures
        .iter()
        .map(crate::texture::Texture::device_bytes)
        .sum();
    let geometry = vertices * crate::mesh::GPU_VERTEX_BYTES + indices * 4 + texels;
    // Colour (at most 8 bytes a texel) and depth (4), and their readbacks;
    // with multisampling, the samples besides.
    let pixels = u64::from(scene.output.width) * u64::from(scene.output.height);
    let samples = u64::from(scene.output.samples);
    let images = pixels * (2 + if samples > 1 { samples } else { 0 }) * (8 + 4);
    let budget = limits.device_local_bytes / 2;
    let (views, cubes, planes) = crate::optics::ViewImages::bytes_of(scene, methods);
    let layers = limits.max_image_layers;
    if 6 * cubes as u32 > layers || 2 * planes as u32 > layers {
        return Err(Error::Usage(format!(
            "{}: {cubes} objects are cube-mapped (six layers each) and {planes} planar (two \
             each); this device's images hold {layers} layers, so at most {} and {}: let \
             fewer objects reflect or refract",
            scene.path.display(),
            layers / 6,
            layers / 2
        )));
    }
    // Each view draws the scene again: their work grows with the reflectors
    // times the scene, so it is bounded before any view is laid out.
    let triangles: u64 = meshes.iter().map(|m| m.triangle_count() as u64).sum();
    let view_count = 6 * cubes as u64 + 2 * planes as u64;
    if view_count.saturating_mul(triangles) > MAX_VIEW_TRIANGLES {
        return Err(Error::Usage(format!(
            "{}: {cubes} cube-mapped object(s) (six views each) and {planes} planar one(s) (two \
             each) would draw the scene's {triangles} triangles {view_count} times, beyond the \
             {MAX_VIEW_TRIANGLES} triangles a frame's reflection views may draw: let fewer \
             objects reflect or refract, or use fewer triangles",
            scene.path.display()
        )));
    }
    if views > budget.min(MAX_VIEW_BYTES) {
        return Err(Error::Usage(format!(
            "{}: the reflection views need {} MiB ({cubes} cube-mapped object(s), 6 faces of \
             {2} x {2} each; {planes} planar one(s), 2 views of the image size each); the \
             budget is {3} MiB: lower [lighting] cube_map, or the image size",
            scene.path.display(),
            views >> 20,
            scene.lighting.cube_map,
            budget.min(MAX_VIEW_BYTES) >> 20
        )));
    }
    if geometry + images > budget {
        return Err(Error::input(
            scene.output.size_at.clone(),
            format!(
                "this frame needs {} MiB of device memory ({} MiB of geometry, {} MiB of images); \
                 the budget is half the device's {} MiB",
                (geometry + images) >> 20,
                geometry >> 20,
                images >> 20,
                (budget * 2) >> 20
            ),
        ));
    }
    // A layer each, six for a point light's cube (and a wide spot's).
    let side = u64::from(shadow_plan.size);
    let shadow_maps = shadow_plan.layers.len() as u64 * side * side * 4;
    if geometry + images + shadow_maps > budget {
        return Err(Error::Usage(format!(
            "{}: the shadow maps need {} MiB ({} layer(s) of {side} x {side}) beside \
             {} MiB of geometry and images; the budget is half the device's {} MiB: lower \
             [lighting] shadow_map (with quality = \"auto\", raise the tolerance), or let \
             fewer lights cast shadows",
            scene.path.display(),
            shadow_maps >> 20,
            shadow_plan.layers.len(),
            (geometry + images) >> 20,
            (budget * 2) >> 20
        )));
    }
    Ok(Memory {
        geometry,
        images,
        views,
        shadow_maps,
        budget,
    })
}

/// The light kinds an object's lights have: (some positional, some spot).
pub fn light_kinds(scene: &Scene, lights: &Range<usize>) -> (bool, bool) {
    let kinds = &scene.lights[lights.clone()];
    (
        kinds
            .iter()
            .any(|l| !matches!(l.kind, LightKind::Directional { .. })),
        kinds
            .iter()
            .any(|l| matches!(l.kind, LightKind::Spot { .. })),
    )
}

/// Whether the camera is orthographic.
pub fn orthographic(scene: &Scene) -> bool {
    matches!(scene.camera.lens, Lens::Orthographic { .. })
}

/// The filter maps are read with.
pub fn pcf(scene: &Scene) -> bool {
    scene.lighting.shadow_filter == ShadowFilter::Pcf
}
