//! The scene model: what a scene file says, parsed, checked and resolved into
//! f64 camera, lights, materials and objects. The GPU renderer and the CPU
//! reference both start from a `Scene`; meshes are built from it next
//! (`crate::mesh`).

pub mod camera;
pub mod schema;

use std::ops::{Range, RangeInclusive};
use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3};

pub use camera::Camera;
use schema::{v3, MaterialRef, RawMaterial, RawScene};
pub use schema::{
    ColorSpace, Cull, Interpolation, LightType, Normals, OutputFormat, Projection, Shading,
    SpecularModel, Surface,
};

use crate::error::{Error, FileLoc, Result};
use crate::light::{Light, LightKind, MAX_LIGHTS};
use crate::material::{self, Material};

/// Largest image side accepted from a scene (a sanity bound); the device's own,
/// usually smaller, limit is checked when rendering.
pub const MAX_IMAGE_SIDE: u32 = 65536;

/// The largest far / near ratio of a perspective camera: with 24-bit or f32
/// depth, a surface at the far plane is then still 2^4 steps of depth
/// (1 - near/far) from the clear value 1.
pub const MAX_DEPTH_RATIO: f64 = 1e6;

/// The sphere and torus segments a scene or `--segments` may ask for.
pub const SEGMENTS: RangeInclusive<u32> = 3..=4096;

fn segments_rule() -> String {
    format!(
        "must be between {} and {}",
        SEGMENTS.start(),
        SEGMENTS.end()
    )
}

/// A sample count: 1 (no multisampling), 2, 4 or 8.
pub fn check_samples(n: u32) -> std::result::Result<u32, String> {
    if matches!(n, 1 | 2 | 4 | 8) {
        Ok(n)
    } else {
        Err(format!("samples must be 1, 2, 4 or 8, found {n}"))
    }
}

/// Checks a `quality = "auto"` tolerance (a fraction of full scale), as the
/// scene key and `--tolerance` both take it; the error completes "tolerance ...".
pub fn check_tolerance(t: f64) -> std::result::Result<f64, String> {
    if t > 0.0 && t <= 1.0 {
        Ok(t)
    } else {
        Err("must be in (0, 1] (1/255 is one 8-bit level)".into())
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    pub width: u32,
    pub height: u32,
    pub background: DVec3,
    /// RGBA output, alpha 0 where nothing was drawn (`alpha = true` or
    /// `background = "transparent"`).
    pub alpha: bool,
    /// Samples a pixel (1, 2, 4 or 8): multisampling, resolved before readback.
    pub samples: u32,
    pub format: OutputFormat,
    /// Ordered (Bayer 4x4) dithering before quantisation to `format`.
    pub dither: bool,
    pub color_space: ColorSpace,
    /// Where the image size is set (for errors about it, such as a device's
    /// limit): the `width` key, else `height`, else the file.
    pub size_at: FileLoc,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Lighting {
    pub global_ambient: DVec3,
    pub local_viewer: bool,
    /// Pipelines specialised to the lights the scene has (false: the general one).
    pub specialize: bool,
    /// With `specialize`: a draw lit by one light has that light's values
    /// compiled into its pipeline. Not a scene key: on unless a program (a
    /// benchmark) turns it off to measure it.
    pub constant_lights: bool,
    /// Every draw writes one constant colour, unlit: the cost floor of the
    /// scene's triangles (`bench --floor`). Not a scene key.
    pub floor: bool,
    /// Triangles the GPU would draw nothing of (back faces of culled meshes
    /// and, with `coverless_on_host`, triangles that cover no pixel centre)
    /// are left out of the index buffer at prepare (`mesh::drawn`). Not a
    /// scene key: on unless the camera may move, shadow maps are drawn, or a
    /// benchmark turns it off to measure it.
    pub cull_on_host: bool,
    /// With `cull_on_host`, single-sampled: triangles that cover no pixel
    /// centre are left out too. Not a scene key: on unless a benchmark turns
    /// it off to measure it.
    pub coverless_on_host: bool,
    /// The tolerance of `quality = "auto"` (a fraction of full scale).
    pub tolerance: f64,
    /// Texels a side of each shadow map (a cube face's, for a point light).
    pub shadow_map: u32,
    pub shadow_filter: schema::ShadowFilter,
    pub shadow_method: schema::ShadowMethod,
    pub reflection_method: schema::ReflectionMethod,
    /// Texels a side of each cube-map face (`CUBE_MAP_SIZES`).
    pub cube_map: u32,
    /// Texture maps' anisotropic filtering: at most this many samples
    /// along a pixel's footprint (1: none), where the device filters so.
    pub anisotropy: u32,
    /// `quality = "auto"` sizes the shadow maps (`Renderer::plan`):
    /// set where some object is auto and the scene does not give `shadow_map`.
    pub shadow_map_auto: bool,
    /// Whether the scene gives `shadow_map` and `shadow_filter` itself
    /// (`quality = "auto"` chooses them otherwise).
    pub shadow_map_given: bool,
    pub shadow_filter_given: bool,
}

/// A built-in shape a shadow ray can be tested against exactly
/// (`crate::shadows`; the values are `glsl/shadows.glsl`'s).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShadowShape {
    /// The unit sphere of the object's space.
    Sphere = 0,
    /// The square -1..1 of the object's XZ plane.
    Plane = 1,
    /// The cube -1..1.
    Cube = 2,
}

/// Most ray tests (lights times ray-cast casters) a frame has: the
/// `Shadows` uniforms of `glsl/shadows.glsl` hold so many.
pub const MAX_RAY_TESTS: usize = 80;

/// The ray tests a scene's lights and objects would make if every
/// ray-castable caster were ray-cast: shadow-casting lights times those.
pub fn ray_tests_of(lights: &[Light], objects: &[Object]) -> usize {
    let lights = lights.iter().filter(|l| l.shadow).count();
    lights * objects.iter().filter(|o| o.casts_by_ray()).count()
}

/// An equirectangular environment: texel (x, y) holds the colour seen in
/// the world-space direction of longitude 2 pi (x + 0.5) / width - pi
/// (0 looking down -z, growing towards +x) and polar angle pi (y + 0.5) /
/// height from +y. Its values are linear colours, as every colour of a
/// scene is (the default linear output writes them back as they are).
#[derive(Clone, PartialEq)]
pub struct EnvironmentImage {
    pub width: u32,
    pub height: u32,
    /// RGBA, 8 bits a channel, rows from the top.
    pub rgba: Vec<u8>,
    /// The file it was read from (an input no output may replace).
    pub path: PathBuf,
}

impl std::fmt::Debug for EnvironmentImage {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "EnvironmentImage({}x{})", self.width, self.height)
    }
}

impl EnvironmentImage {
    /// The largest side an environment image may have.
    pub const MAX_SIDE: u32 = 16384;

    /// A PNG file read whole, at most `MAX_SIDE` a side.
    pub fn read(path: &Path) -> Result<EnvironmentImage> {
        let image = crate::input::read_png(path)?;
        let max = Self::MAX_SIDE;
        if image.width > max || image.height > max {
            return Err(Error::Usage(format!(
                "{} is {}x{}: at most {max} a side",
                path.display(),
                image.width,
                image.height
            )));
        }
        Ok(EnvironmentImage {
            width: image.width,
            height: image.height,
            rgba: image.rgba,
            path: path.to_owned(),
        })
    }

    /// The texel seen along world-space direction `d` (nearest; as
    /// `glsl/optics.glsl` `environment_seen` has it).
    pub fn seen(&self, d: DVec3) -> DVec3 {
        let d = d.normalize_or_zero();
        let u = 0.5 + d.x.atan2(-d.z) / std::f64::consts::TAU;
        let v = d.y.clamp(-1.0, 1.0).acos() / std::f64::consts::PI;
        let x = ((u * f64::from(self.width)).floor().max(0.0) as u32).min(self.width - 1);
        let y = ((v * f64::from(self.height)).floor().max(0.0) as u32).min(self.height - 1);
        let i = 4 * (y as usize * self.width as usize + x as usize);
        DVec3::new(
            f64::from(self.rgba[i]),
            f64::from(self.rgba[i + 1]),
            f64::from(self.rgba[i + 2]),
        ) / 255.0
    }
}

/// The sizes a shadow map may have, texels a side.
pub const SHADOW_MAP_SIZES: std::ops::RangeInclusive<u32> = 16..=8192;

/// Most objects reflected and refracted rays are traced among (the
/// `Traced` uniforms of `glsl/optics.glsl`).
pub const MAX_TRACED: usize = 64;

/// The sizes `[lighting] cube_map` accepts: texels a side of each face
/// (at 2048, six RGBA16 faces take 192 MiB a reflector).
pub const CUBE_MAP_SIZES: std::ops::RangeInclusive<u32> = 8..=2048;

/// The geometry an object is made of, before tessellation and normals.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshSource {
    Sphere {
        segments: u32,
    },
    Cube,
    Plane {
        subdivisions: u32,
    },
    Torus {
        segments: u32,
    },
    /// A mesh file; `part`: only its faces of that material slot
    /// (`mesh::file::materials`), when its own materials are used.
    File {
        path: PathBuf,
        format: MeshFormat,
        part: Option<u32>,
    },
}

/// A mesh file's format, from its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    Obj,
    Ply,
    Stl,
    Gltf,
}

impl MeshFormat {
    /// The extensions read, as a scene's `mesh` key names them.
    pub const EXTENSIONS: &'static str = ".obj, .ply, .stl, .gltf or .glb";

    pub fn of(path: &Path) -> Option<MeshFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "obj" => MeshFormat::Obj,
            "ply" => MeshFormat::Ply,
            "stl" => MeshFormat::Stl,
            "gltf" | "glb" => MeshFormat::Gltf,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            MeshFormat::Obj => "OBJ",
            MeshFormat::Ply => "PLY",
            MeshFormat::Stl => "STL",
            MeshFormat::Gltf => "glTF",
        }
    }
}

impl MeshSource {
    /// "a sphere", "an OBJ mesh", ...: for messages.
    pub fn describe(&self) -> String {
        match self {
            MeshSource::Sphere { .. } => "a sphere".into(),
            MeshSource::Cube => "a cube".into(),
            MeshSource::Plane { .. } => "a plane".into(),
            MeshSource::Torus { .. } => "a torus".into(),
            MeshSource::File { path, format, .. } => {
                format!("the {} mesh {}", format.name(), path.display())
            }
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    pub mesh: MeshSource,
    pub subdivide: u32,
    /// `None`: the OBJ file's normals when it has them, else smooth.
    pub normals: Option<Normals>,
    /// `weld`: `None` welds a mesh file exactly when it has no normals.
    pub weld: Option<bool>,
    /// `weld_tolerance`, object units (0: identical positions only).
    pub weld_tolerance: f64,
    pub material: Material,
    /// It blocks shadow-casting lights from what is behind it.
    pub cast_shadows: bool,
    /// Shadows fall on it.
    pub receive_shadows: bool,
    /// No `material` key: a mesh file's own materials, where it has them,
    /// colour its faces (`mesh::split_by_file_material`).
    pub file_materials: bool,
    pub shading: Shading,
    pub model: SpecularModel,
    pub interpolation: Interpolation,
    pub cull: Cull,
    /// Object to world: translate * rotate(z * y * x) * scale.
    pub transform: DMat4,
    /// Where in the image the object is drawn (x, y, width, height); `None`:
    /// the whole image. Set by programs (the gallery), not by scene files.
    pub viewport: Option<[u32; 4]>,
    /// Which of the scene's lights light it; `None`: all. Set by programs.
    pub lights: Option<Range<usize>>,
    /// `quality = "auto"`: shading and tessellation are chosen by `quality::apply`.
    pub auto_quality: bool,
    pub normal_matrix: schema::NormalMatrix,
    /// `surface = "ray-cast"` (spheres only): lit per fragment at the exact
    /// sphere, inside a bounding polyhedron (`mesh::primitives::sphere_bound`).
    pub surface: Surface,
    /// A mesh file's level of detail: simplified towards this many triangles
    /// (`mesh::lod`). Not a scene key: `quality = "auto"` sets it.
    pub simplify: Option<usize>,
    /// Drawn by the camera (false: it only casts shadows, as a reflector
    /// does in the views of its own cube map).
    pub visible: bool,
    /// Where the object is in the scene file (its `[[object]]` table), for
    /// errors found after parsing: its mesh, its budget.
    pub at: FileLoc,
    /// Its texture map (`crate::texture`): the scene's `texture`, or its
    /// mesh file's material's; and the file's material's specular and
    /// emission maps.
    pub texture: Option<crate::texture::Texture>,
    pub specular_texture: Option<crate::texture::Texture>,
    pub emission_texture: Option<crate::texture::Texture>,
    /// Its mesh's vertex colours, where it has them, replace the
    /// material's ambient and diffuse (`glColorMaterial(GL_AMBIENT_AND_DIFFUSE)`).
    pub vertex_colors: bool,
}

impl Object {
    /// The exact shape of a built-in sphere, plane or cube (not subdivided
    /// or simplified), which a shadow ray can be tested against.
    pub fn shadow_shape(&self) -> Option<ShadowShape> {
        if self.subdivide != 0 || self.simplify.is_some() {
            return None;
        }
        match self.mesh {
            MeshSource::Sphere { .. } => Some(ShadowShape::Sphere),
            MeshSource::Plane { .. } => Some(ShadowShape::Plane),
            MeshSource::Cube => Some(ShadowShape::Cube),
            _ => None,
        }
    }

    /// It reflects or refracts.
    pub fn optical(&self) -> bool {
        self.material.reflect > 0.0 || self.material.refract > 0.0
    }

    /// An exact shape reflected and refracted rays can be traced against: a
    /// built-in sphere or plane, not subdivided or simplified.
    pub fn traceable(&self) -> bool {
        matches!(
            self.mesh,
            MeshSource::Sphere { .. } | MeshSource::Plane { .. }
        ) && self.subdivide == 0
            && self.simplify.is_none()
    }

    /// A flat reflector: a built-in plane (subdivided or not).
    pub fn flat(&self) -> bool {
        matches!(self.mesh, MeshSource::Plane { .. })
    }

    /// It casts shadows and its shape can be ray-cast.
    pub fn casts_by_ray(&self) -> bool {
        self.cast_shadows && self.shadow_shape().is_some()
    }

    /// The viewport in an image of `width` x `height`.
    pub fn viewport_in(&self, width: u32, height: u32) -> [u32; 4] {
        self.viewport.unwrap_or([0, 0, width, height])
    }

    /// The range of the scene's lights this object uses.
    pub fn light_range(&self, light_count: usize) -> Range<usize> {
        self.lights.clone().unwrap_or(0..light_count)
    }
}

/// Camera changes a command line asks for (`Scene::set_view`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct View {
    pub eye: Option<DVec3>,
    pub target: Option<DVec3>,
    pub up: Option<DVec3>,
    /// Degrees (perspective cameras).
    pub fov: Option<f64>,
    /// Degrees about `up`, around the target (`Camera::orbit`).
    pub azimuth: Option<f64>,
    /// Degrees above the plane across `up`.
    pub elevation: Option<f64>,
    /// Place the camera so every object fills the view.
    pub fit: bool,
}

/// How the warning for a scene without lights begins (`Scene::add_headlight`
/// takes it back).
const NO_LIGHT: &str = "no [[light]]: ";

/// A scene whose objects only their emission and the global ambient light
/// looks broken (the default material's ambient under the default global
/// ambient is 10/255): say so, and how to light it. A scene that raises
/// the global ambient above its default lights itself so on purpose.
fn no_light_warning(
    path: &Path,
    lighting: &Lighting,
    lights: &[Light],
    objects: &[Object],
) -> Option<String> {
    let dark = objects.iter().any(|o| o.material.emission == DVec3::ZERO);
    let default_ambient = lighting.global_ambient.max_element() <= 0.2;
    (lights.is_empty() && dark && default_ambient).then(|| {
        format!(
            "{}: {NO_LIGHT}only emission and the global ambient light this scene; add one \
             ([[light]] with type = \"directional\" and to_light = [x, y, z], or a point \
             light's position), or render with --headlight",
            path.display()
        )
    })
}

#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The scene file, for messages; meshes have already been resolved against its folder.
    pub path: PathBuf,
    pub output: Output,
    pub camera: Camera,
    /// `[camera] fit = true` (or `--fit`): the camera is placed so every
    /// object fills the view, once the meshes are known (`mesh::fit_camera`).
    pub fit_camera: bool,
    pub lighting: Lighting,
    pub lights: Vec<Light>,
    pub objects: Vec<Object>,
    /// What a reflected or refracted ray sees when it meets nothing (linear RGB).
    pub environment: DVec3,
    /// `[environment] image`: what such a ray sees in each direction instead.
    pub environment_image: Option<std::sync::Arc<EnvironmentImage>>,
    /// `[environment] background`: where nothing is drawn, each pixel shows
    /// the environment its ray sees (`backdrop`).
    pub environment_background: bool,
    /// What was read past or stood in for (MTL keys shadelab does not use,
    /// a missing material library, ...), one line each, for the user.
    pub warnings: Vec<String>,
}

impl Scene {
    /// What a ray along eye-space direction `d` sees when it meets nothing:
    /// the environment image's texel that way, or the environment colour.
    pub fn environment_seen(&self, d: DVec3) -> DVec3 {
        match &self.environment_image {
            Some(image) => image.seen(self.camera.view().inverse().transform_vector3(d)),
            None => self.environment,
        }
    }

    /// What each pixel shows where nothing is drawn, linear, row by row:
    /// with `[environment] background`, the environment its centre's ray
    /// sees (the same lookup reflections make); else None, the output's
    /// background colour everywhere.
    pub fn backdrop(&self) -> Option<Vec<DVec3>> {
        if !self.environment_background {
            return None;
        }
        let (w, h) = (self.output.width as usize, self.output.height as usize);
        let unproject = self.camera.projection().inverse();
        let mut out = Vec::with_capacity(w * h);
        for y in 0..h {
            for x in 0..w {
                let ndc_x = (x as f64 + 0.5) / w as f64 * 2.0 - 1.0;
                let ndc_y = (y as f64 + 0.5) / h as f64 * 2.0 - 1.0;
                let at = |z: f64| {
                    let p = unproject * glam::DVec4::new(ndc_x, ndc_y, z, 1.0);
                    p.truncate() / p.w
                };
                let d = (at(1.0) - at(0.0)).normalize_or_zero();
                out.push(self.environment_seen(d).clamp(DVec3::ZERO, DVec3::ONE));
            }
        }
        Some(out)
    }

    /// Reads and checks a scene file.
    pub fn load(path: &Path) -> Result<Scene> {
        let text = crate::input::read_text(path, "scene", crate::input::MAX_SCENE_BYTES)?;
        Scene::parse(path, &text)
    }

    /// Parses scene text; `path` names it in messages and anchors relative mesh paths.
    pub fn parse(path: &Path, text: &str) -> Result<Scene> {
        let raw: RawScene = toml::from_str(text).map_err(|e| {
            let loc = match e.span() {
                Some(span) => FileLoc::at_offset(path, text, span.start),
                None => FileLoc::file(path),
            };
            // One line: toml's messages sometimes add an "expected ..." line.
            let message = e.message().trim().lines().collect::<Vec<_>>().join("; ");
            Error::input(loc, message)
        })?;
        Resolver {
            path,
            text,
            lines: crate::error::Lines::new(text),
        }
        .scene(raw)
    }

    /// `--tolerance T`: every object gets `quality = "auto"` with tolerance
    /// `t`. The choice itself is made afterwards, by `quality::resolve`.
    pub fn set_auto_quality(&mut self, t: f64) -> Result<()> {
        check_tolerance(t).map_err(|e| Error::Usage(format!("--tolerance {e}, found {t}")))?;
        self.lighting.tolerance = t;
        for o in &mut self.objects {
            o.auto_quality = true;
        }
        Ok(())
    }

    /// Changes the image size (the `--width` and `--height` options).
    /// Adds a headlight: a white directional light from the eye towards
    /// the target (as f3d's), for the camera as it is now; the warning that
    /// the scene has no light goes.
    pub fn add_headlight(&mut self) -> Result<()> {
        if self.lights.len() >= MAX_LIGHTS {
            return Err(Error::Usage(format!(
                "{}: --headlight would make {} lights; at most {MAX_LIGHTS} are supported",
                self.path.display(),
                self.lights.len() + 1
            )));
        }
        self.lights.push(Light {
            kind: LightKind::Directional {
                to_light: (self.camera.eye - self.camera.target).normalize(),
            },
            ambient: DVec3::ZERO,
            diffuse: DVec3::ONE,
            specular: DVec3::ONE,
            attenuation: DVec3::X,
            shadow: false,
        });
        self.warnings.retain(|w| !w.contains(NO_LIGHT));
        Ok(())
    }

    /// The camera's eye, target, up and field of view as options give them,
    /// then `--azimuth` and `--elevation` about the target; checked as the
    /// scene's keys are (`what` names the options in errors).
    pub fn set_view(&mut self, view: &View) -> Result<()> {
        let c = &mut self.camera;
        c.eye = view.eye.unwrap_or(c.eye);
        c.target = view.target.unwrap_or(c.target);
        c.up = view.up.unwrap_or(c.up);
        if let Some(fov) = view.fov {
            match &mut c.lens {
                camera::Lens::Perspective { fov_y } if fov > 0.0 && fov < 180.0 => *fov_y = fov,
                camera::Lens::Perspective { .. } => {
                    return Err(Error::Usage(format!(
                        "--fov {fov}: must be between 0 and 180 degrees"
                    )))
                }
                camera::Lens::Orthographic { .. } => {
                    return Err(Error::Usage(
                        "--fov applies to a perspective camera; this one is orthographic".into(),
                    ))
                }
            }
        }
        let bad = |m: &str| Err(Error::Usage(format!("camera (from the options): {m}")));
        let forward = c.target - c.eye;
        if !forward.is_finite() || forward.length() < 1e-12 {
            return bad("eye and target must be distinct, finite points");
        }
        if c.up.length() < 1e-12 || !c.up.is_finite() {
            return bad("up must be a finite, non-zero vector");
        }
        if view.azimuth.is_some() || view.elevation.is_some() {
            // Absolute angles; the one not given is the scene's eye's.
            let (azimuth_now, elevation_now) = c.angles();
            let elevation = view.elevation.unwrap_or(elevation_now);
            if elevation.is_nan() || elevation.abs() >= 90.0 {
                return bad("--elevation must be between -90 and 90 degrees (exclusive)");
            }
            let azimuth = view.azimuth.unwrap_or(azimuth_now);
            if !azimuth.is_finite() {
                return bad("--azimuth must be a finite number of degrees");
            }
            c.orbit(azimuth, elevation);
        }
        if (c.target - c.eye)
            .normalize()
            .cross(c.up.normalize())
            .length()
            < 1e-9
        {
            return bad("up is parallel to the viewing direction");
        }
        if view.fit {
            self.fit_camera = true;
        }
        // A fit places the camera anew: its own check follows it.
        if !self.fit_camera {
            self.check_view_fits_f32("the camera the options give")?;
        }
        Ok(())
    }

    /// What the scene file's checks say of its lights and objects, again for
    /// the camera as it is now (`camera_is` says which: options, a fit or a
    /// turntable moved it): the first light beyond `MAX_EYE_REACH` or whose
    /// values overflow the GPU's 32-bit floats, or object whose matrices do.
    pub fn check_view_fits_f32(&self, camera_is: &str) -> Result<()> {
        self.check_camera_fits_f32(&self.camera, camera_is)
    }

    /// `check_view_fits_f32` for this scene seen from `camera`.
    pub fn check_camera_fits_f32(&self, camera: &camera::Camera, camera_is: &str) -> Result<()> {
        for (k, light) in self.lights.iter().enumerate() {
            let why = match light_beyond_reach(light, camera) {
                Some(d) => light_reach_message(d),
                None if !light_fits_f32(light, camera) => {
                    "its values overflow the GPU's 32-bit floats".to_string()
                }
                None => continue,
            };
            return Err(Error::Usage(format!(
                "{}: light {} seen from {camera_is}: {why}",
                self.path.display(),
                k + 1
            )));
        }
        if let Some(o) = self.objects.iter().find(|o| !object_fits_f32(o, camera)) {
            return Err(Error::input(
                o.at.clone(),
                format!("this object's matrices overflow or are singular seen from {camera_is}"),
            ));
        }
        Ok(())
    }

    pub fn set_size(&mut self, width: Option<u32>, height: Option<u32>) -> Result<()> {
        for (v, what) in [(width, "--width"), (height, "--height")] {
            if let Some(n) = v {
                if n == 0 || n > MAX_IMAGE_SIDE {
                    return Err(Error::Usage(format!(
                        "{what} must be between 1 and {MAX_IMAGE_SIDE}, found {n}"
                    )));
                }
            }
        }
        if width.is_some() || height.is_some() {
            // Errors of the size name the options, not the file's keys.
            self.output.size_at = FileLoc::file("--width, --height");
        }
        self.output.width = width.unwrap_or(self.output.width);
        self.output.height = height.unwrap_or(self.output.height);
        self.camera.aspect = f64::from(self.output.width) / f64::from(self.output.height);
        Ok(())
    }

    /// Sets the tessellation of every sphere and torus (the `--segments` option).
    pub fn set_segments(&mut self, segments: u32) -> Result<()> {
        if !SEGMENTS.contains(&segments) {
            return Err(Error::Usage(format!(
                "--segments {}, found {segments}",
                segments_rule()
            )));
        }
        for o in &mut self.objects {
            match &mut o.mesh {
                MeshSource::Sphere { segments: s } | MeshSource::Torus { segments: s } => {
                    *s = segments
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Applies a shading mode to every object (the `--shading` option).
    /// Applies a shading mode to every object (the `--shading` option); a
    /// ray-cast sphere is drawn as a tessellated one, so the mode applies.
    pub fn set_shading(&mut self, shading: Shading) {
        for o in &mut self.objects {
            o.shading = shading;
            o.surface = Surface::Mesh;
        }
    }

    /// Applies a specular model to every object (the `--model` option).
    pub fn set_model(&mut self, model: SpecularModel) {
        for o in &mut self.objects {
            o.model = model;
        }
    }

    /// An object's matrices for this scene's camera, its normal matrix as the object asks.
    pub fn transforms(&self, o: &Object) -> camera::Transforms {
        let mut t = self.camera.transforms(&o.transform);
        if o.normal_matrix == schema::NormalMatrix::ModelView {
            t.normal = camera::well_scaled(glam::DMat3::from_mat4(t.model_view));
        }
        t
    }

    /// Every light in the camera's eye space.
    pub fn eye_lights(&self) -> Vec<crate::light::EyeLight> {
        let view = self.camera.view();
        self.lights.iter().map(|l| l.to_eye(&view)).collect()
    }
}

/// The scene's own materials, by canonical name, looked up by hash (the
/// first of a name wins, as a search in order would find it).
#[derive(Default)]
struct Named {
    list: Vec<(String, Material)>,
    index: std::collections::HashMap<String, usize>,
}

/// Turns the raw schema into the model, reporting problems at their place in the file.
struct Resolver<'a> {
    path: &'a Path,
    text: &'a str,
    /// The text's line starts, found once: every object is located.
    lines: crate::error::Lines,
}

/// The first span of a value the file gives (defaults have empty spans):
/// where an error about a value derived from several keys points.
fn given(spans: &[Range<usize>]) -> Range<usize> {
    spans
        .iter()
        .find(|s| !s.is_empty())
        .cloned()
        .unwrap_or(0..0)
}

impl Resolver<'_> {
    fn loc(&self, span: Range<usize>) -> FileLoc {
        if span.is_empty() {
            FileLoc::file(self.path)
        } else {
            self.lines.at(self.path, self.text, span.start)
        }
    }

    /// A vector the GPU receives (in a matrix or as is): each component must
    /// fit its 32-bit floats.
    fn gpu_vec3(&self, v: &toml::Spanned<schema::Vec3>, what: &str) -> Result<DVec3> {
        let d = v3(*v.get_ref());
        if !d.to_array().iter().all(|x| schema::fits_f32(*x)) {
            return Err(self.err(
                v.span(),
                format!("{what} overflows the GPU's 32-bit floats"),
            ));
        }
        Ok(d)
    }

    fn err(&self, span: Range<usize>, message: impl Into<String>) -> Error {
        Error::input(self.lines.at(self.path, self.text, span.start), message)
    }

    fn scene(&self, raw: RawScene) -> Result<Scene> {
        let output = Output {
            width: self.side(&raw.output.width, "width")?,
            height: self.side(&raw.output.height, "height")?,
            background: raw.output.background.0.unwrap_or(DVec3::ZERO),
            alpha: raw.output.alpha || raw.output.background.0.is_none(),
            samples: self.samples(&raw.output.samples)?,
            format: raw.output.format,
            dither: raw.output.dither,
            color_space: raw.output.color_space,
            size_at: self.loc(given(&[raw.output.width.span(), raw.output.height.span()])),
        };
        let camera = self.camera(&raw.camera, output.width, output.height)?;
        if !(camera.view().is_finite() && camera.projection().is_finite()) {
            let c = &raw.camera;
            return Err(self.err(
                given(&[
                    c.height.span(),
                    c.fov_y.span(),
                    c.near.span(),
                    c.far.span(),
                    c.eye.span(),
                    c.target.span(),
                ]),
                "the camera's matrices overflow: its values are too large",
            ));
        }
        if !all_fit_f32(&camera.projection().to_cols_array()) {
            let c = &raw.camera;
            return Err(self.err(
                given(&[c.fov_y.span(), c.height.span(), c.near.span(), c.far.span()]),
                "the camera's projection overflows the GPU's 32-bit floats: fov_y or height is \
                 too small, or near and far too close",
            ));
        }
        let lighting = Lighting {
            global_ambient: raw.lighting.global_ambient.0,
            local_viewer: raw.lighting.local_viewer,
            specialize: raw.lighting.specialize,
            constant_lights: true,
            floor: false,
            cull_on_host: true,
            coverless_on_host: true,
            tolerance: {
                let t = raw.lighting.tolerance.get_ref().0;
                check_tolerance(t).map_err(|e| {
                    self.err(raw.lighting.tolerance.span(), format!("tolerance {e}"))
                })?
            },
            shadow_map: self.texels(&raw.lighting.shadow_map, "shadow_map", SHADOW_MAP_SIZES)?,
            shadow_filter: raw.lighting.shadow_filter.unwrap_or_default(),
            shadow_method: *raw.lighting.shadow_method.get_ref(),
            reflection_method: *raw.lighting.reflection_method.get_ref(),
            cube_map: self.texels(&raw.lighting.cube_map, "cube_map", CUBE_MAP_SIZES)?,
            anisotropy: self.anisotropy(&raw.lighting.anisotropy)?,
            shadow_map_auto: false,
            shadow_map_given: !raw.lighting.shadow_map.span().is_empty(),
            shadow_filter_given: raw.lighting.shadow_filter.is_some(),
        };
        if raw.lights.len() > MAX_LIGHTS {
            let span = raw.lights[MAX_LIGHTS].span();
            return Err(self.err(span, format!("at most {MAX_LIGHTS} lights are supported")));
        }
        let lights: Vec<Light> = raw
            .lights
            .iter()
            .map(|l| self.light(l))
            .collect::<Result<_>>()?;
        for (light, raw_light) in lights.iter().zip(&raw.lights) {
            if let Some(d) = light_beyond_reach(light, &camera) {
                return Err(self.err(
                    raw_light.span(),
                    format!("this light: {}", light_reach_message(d)),
                ));
            }
            if !light_fits_f32(light, &camera) {
                return Err(self.err(
                    raw_light.span(),
                    "this light's values overflow the GPU's 32-bit floats",
                ));
            }
        }

        let mut named = Named::default();
        for (name, m) in &raw.materials {
            let name = material::canonical_name(name);
            let index = named.list.len();
            named.index.entry(name.clone()).or_insert(index);
            named.list.push((name, self.material(m.get_ref())?));
        }
        let mut objects = Vec::new();
        for spanned_object in &raw.objects {
            let o = spanned_object.get_ref();
            let mut object = self.object(o, &raw.lighting, &named)?;
            object.at = self.loc(spanned_object.span());
            // No NaN or Inf may reach a pixel: every matrix must be finite, in
            // the f32 the GPU gets as well as in f64.
            if !object_fits_f32(&object, &camera) {
                return Err(self.err(
                    given(&[
                        o.translate.span(),
                        o.scale.span(),
                        o.rotate.span(),
                        spanned_object.span(),
                    ]),
                    "this object's matrices overflow or are singular: translate, rotate or scale is too extreme",
                ));
            }
            objects.push(object);
        }
        self.check_shadow_method(&raw, &lighting, &lights, &objects)?;
        check_reflection_method(lighting.reflection_method, &objects)
            .map_err(|(_, e)| self.err(raw.lighting.reflection_method.span(), e))?;
        let environment = match raw.environment.color {
            Some(c) => c.0,
            None if output.alpha => DVec3::ZERO,
            None => output.background,
        };
        let environment_image = match &raw.environment.image {
            None => None,
            Some(name) => Some(std::sync::Arc::new(self.environment_image(name)?)),
        };
        let environment_background = *raw.environment.background.get_ref();
        if environment_background && output.alpha {
            return Err(self.err(
                raw.environment.background.span(),
                "background = true fills every pixel with the environment, so the image has no \
                 transparent pixels: give [output] a background colour (alpha = false)",
            ));
        }
        let warnings = no_light_warning(self.path, &lighting, &lights, &objects)
            .into_iter()
            .collect();
        Ok(Scene {
            path: self.path.to_owned(),
            output,
            camera,
            fit_camera: raw.camera.fit,
            lighting,
            lights,
            objects,
            environment,
            environment_image,
            environment_background,
            warnings,
        })
    }

    /// A `[lighting]` size in texels a side (`key`: `shadow_map`,
    /// `cube_map`), within `sizes`.
    fn texels(
        &self,
        value: &toml::Spanned<u32>,
        key: &str,
        sizes: std::ops::RangeInclusive<u32>,
    ) -> Result<u32> {
        let n = *value.get_ref();
        if !sizes.contains(&n) {
            return Err(self.err(
                value.span(),
                format!(
                    "{key} must be {} to {} texels a side, found {n}",
                    sizes.start(),
                    sizes.end()
                ),
            ));
        }
        Ok(n)
    }

    /// `shadow_method = "ray-cast"` needs every caster to be a shape it
    /// can test, and no more tests than the uniforms hold.
    fn check_shadow_method(
        &self,
        raw: &RawScene,
        lighting: &Lighting,
        lights: &[Light],
        objects: &[Object],
    ) -> Result<()> {
        if lighting.shadow_method == schema::ShadowMethod::RayCast {
            let tests = ray_tests_of(lights, objects);
            if tests > MAX_RAY_TESTS {
                return Err(self.err(
                raw.lighting.shadow_method.span(),
                format!(
                    "shadow_method = \"ray-cast\" tests at most {} casters (summed over the shadow-casting lights), \
                     this scene has {tests}: use \"auto\" or \"map\"",
                    MAX_RAY_TESTS
                ),
            ));
            }
            let cannot = objects
                .iter()
                .position(|o| o.cast_shadows && o.shadow_shape().is_none());
            if let Some(i) = cannot {
                return Err(self.err(
                raw.lighting.shadow_method.span(),
                format!(
                    "shadow_method = \"ray-cast\" casts the shadows of built-in spheres, planes and cubes \
                     (not subdivided) only; object {} is {}: give it cast_shadows = false, or use \"auto\"",
                    i + 1,
                    objects[i].mesh.describe()
                ),
            ));
            }
        }
        Ok(())
    }

    /// `[environment] image`: a PNG relative to the scene's folder, read
    /// whole (errors at the key), at most `EnvironmentImage::MAX_SIDE` a side.
    fn environment_image(&self, name: &toml::Spanned<String>) -> Result<EnvironmentImage> {
        let dir = self.path.parent().unwrap_or(Path::new(""));
        EnvironmentImage::read(&dir.join(name.get_ref()))
            .map_err(|e| self.err(name.span(), format!("environment image: {e}")))
    }

    /// An object's `texture`: a PNG or JPEG relative to the scene's folder,
    /// read whole (errors at the key), sampled as `texture_wrap` and
    /// `texture_filter` say (repeating and trilinear by default).
    fn texture(
        &self,
        name: &toml::Spanned<String>,
        o: &schema::RawObject,
    ) -> Result<crate::texture::Texture> {
        use crate::texture::Sampler;
        let dir = self.path.parent().unwrap_or(Path::new(""));
        let wrap = o.texture_wrap.unwrap_or_default();
        let filter = o.texture_filter.unwrap_or_default();
        let sampler = Sampler {
            wrap: [wrap; 2],
            mag: filter,
            min: filter,
            mip: Some(filter),
        };
        crate::texture::Texture::read(&dir.join(name.get_ref()), sampler)
            .map_err(|e| self.err(name.span(), format!("texture: {e}")))
    }

    /// `[lighting] anisotropy`: 1 (isotropic) to 16 samples.
    fn anisotropy(&self, v: &toml::Spanned<u32>) -> Result<u32> {
        let a = *v.get_ref();
        if !(1..=16).contains(&a) {
            return Err(self.err(v.span(), format!("anisotropy must be 1 to 16, found {a}")));
        }
        Ok(a)
    }

    fn samples(&self, v: &toml::Spanned<u32>) -> Result<u32> {
        let n = *v.get_ref();
        check_samples(n).map_err(|e| self.err(v.span(), e))
    }

    fn side(&self, v: &toml::Spanned<u32>, what: &str) -> Result<u32> {
        let n = *v.get_ref();
        if n == 0 || n > MAX_IMAGE_SIDE {
            return Err(self.err(
                v.span(),
                format!("{what} must be between 1 and {MAX_IMAGE_SIDE}, found {n}"),
            ));
        }
        Ok(n)
    }

    fn camera(&self, c: &schema::RawCamera, width: u32, height: u32) -> Result<Camera> {
        let eye = self.gpu_vec3(&c.eye, "camera eye")?;
        let target = self.gpu_vec3(&c.target, "camera target")?;
        let up = self.gpu_vec3(&c.up, "camera up")?;
        let forward = target - eye;
        let view_keys = given(&[c.eye.span(), c.target.span()]);
        if !forward.is_finite() {
            return Err(self.err(view_keys, "camera eye and target are too far apart"));
        }
        if forward.length() < 1e-12 {
            return Err(self.err(view_keys, "camera eye and target are the same point"));
        }
        if up.length() < 1e-12 {
            return Err(self.err(c.up.span(), "camera up must not be the zero vector"));
        }
        if forward.normalize().cross(up.normalize()).length() < 1e-9 {
            return Err(self.err(
                given(&[c.up.span(), c.eye.span(), c.target.span()]),
                "camera up is parallel to the viewing direction",
            ));
        }
        let (near, far) = (c.near.get_ref().0, c.far.get_ref().0);
        if far <= near {
            return Err(self.err(c.far.span(), "camera far must be greater than near"));
        }
        let projection = match c.projection {
            Projection::Perspective => {
                let fov = c.fov_y.get_ref().0;
                if !(fov > 0.0 && fov < 180.0) {
                    return Err(self.err(c.fov_y.span(), "fov_y must be between 0 and 180 degrees"));
                }
                if near <= 0.0 {
                    return Err(self.err(c.near.span(), "a perspective camera needs near > 0"));
                }
                // Depth is 1 - near/z near the far plane: past this ratio the
                // depth buffer cannot tell a distant surface from the clear
                // value, and it vanishes.
                if far / near > MAX_DEPTH_RATIO {
                    return Err(self.err(
                        given(&[c.near.span(), c.far.span()]),
                        format!(
                            "far / near is {:.3e}: the depth buffer holds at most {MAX_DEPTH_RATIO:.0e} (raise near or lower far)",
                            far / near
                        ),
                    ));
                }
                camera::Lens::Perspective { fov_y: fov }
            }
            Projection::Orthographic => {
                let h = c.height.get_ref().0;
                if h <= 0.0 {
                    return Err(self.err(c.height.span(), "orthographic height must be positive"));
                }
                camera::Lens::Orthographic { height: h }
            }
        };
        Ok(Camera {
            clip: None,
            eye,
            target,
            up,
            lens: projection,
            near,
            far,
            aspect: f64::from(width) / f64::from(height),
        })
    }

    fn light(&self, l: &toml::Spanned<schema::RawLight>) -> Result<Light> {
        let r = l.get_ref();
        let att = v3(*r.attenuation.get_ref());
        if att.min_element() < 0.0 || att == DVec3::ZERO {
            return Err(self.err(
                r.attenuation.span(),
                "attenuation [kc, kl, kq] must be non-negative and not all zero",
            ));
        }
        let unit = |v: &toml::Spanned<schema::Vec3>, what: &str| {
            let d = v3(*v.get_ref());
            if d.length() < 1e-12 {
                Err(self.err(v.span(), format!("{what} must not be the zero vector")))
            } else {
                Ok(d.normalize())
            }
        };
        let kind = match r.kind {
            schema::LightType::Directional => LightKind::Directional {
                to_light: unit(&r.to_light, "to_light")?,
            },
            schema::LightType::Point => LightKind::Point {
                position: v3(r.position),
            },
            schema::LightType::Spot => {
                let cutoff = r.cutoff.get_ref().0;
                if !((0.0..=90.0).contains(&cutoff) || cutoff == 180.0) {
                    return Err(self.err(
                        r.cutoff.span(),
                        format!("spot cutoff must be in 0..=90 degrees or 180, found {cutoff}"),
                    ));
                }
                let exponent = r.exponent.get_ref().0;
                if exponent < 0.0 {
                    return Err(self.err(r.exponent.span(), "spot exponent must be non-negative"));
                }
                if !schema::fits_f32(exponent) {
                    return Err(self.err(
                        r.exponent.span(),
                        format!("spot exponent {exponent:e} overflows the GPU's 32-bit floats"),
                    ));
                }
                LightKind::Spot {
                    position: v3(r.position),
                    direction: unit(&r.direction, "direction")?,
                    cutoff,
                    exponent,
                }
            }
        };
        Ok(Light {
            kind,
            ambient: r.ambient.0,
            diffuse: r.diffuse.0,
            specular: r.specular.0,
            attenuation: att,
            shadow: r.shadow,
        })
    }

    fn material(&self, m: &RawMaterial) -> Result<Material> {
        m.resolve()
            .map_err(|(span, message)| self.err(span, message))
    }

    /// The geometry an object names: a built-in with its tessellation, or
    /// an OBJ file (relative to the scene's folder) that exists.
    fn mesh_source(&self, o: &schema::RawObject) -> Result<MeshSource> {
        let segments = *o.segments.get_ref();
        let mesh_name = o.mesh.get_ref();
        Ok(match mesh_name.as_str() {
            "sphere" | "torus" if !SEGMENTS.contains(&segments) => {
                return Err(self.err(o.segments.span(), format!("segments {}", segments_rule())));
            }
            "sphere" => MeshSource::Sphere { segments },
            "torus" => MeshSource::Torus { segments },
            "cube" => MeshSource::Cube,
            "plane" => {
                let s = *o.subdivisions.get_ref();
                if !(1..=4096).contains(&s) {
                    return Err(self.err(
                        o.subdivisions.span(),
                        "subdivisions must be between 1 and 4096",
                    ));
                }
                MeshSource::Plane { subdivisions: s }
            }
            other if MeshFormat::of(Path::new(other)).is_some() => {
                let dir = self.path.parent().unwrap_or(Path::new(""));
                let path = dir.join(other);
                if !path.exists() {
                    return Err(self.err(
                        o.mesh.span(),
                        format!("mesh file {} not found", path.display()),
                    ));
                }
                if !path.is_file() {
                    return Err(self.err(
                        o.mesh.span(),
                        format!("mesh file {} is not a regular file", path.display()),
                    ));
                }
                MeshSource::File {
                    format: MeshFormat::of(&path).expect("checked above"),
                    path,
                    part: None,
                }
            }
            other => {
                let hint = material::nearest(other, ["sphere", "cube", "plane", "torus"])
                    .map(|n| format!("; did you mean \"{n}\"?"))
                    .unwrap_or_default();
                return Err(self.err(
                    o.mesh.span(),
                    format!("unknown mesh \"{other}\": expected sphere, cube, plane, torus or a path to an {} file{hint}", MeshFormat::EXTENSIONS),
                ));
            }
        })
    }

    fn object(
        &self,
        o: &schema::RawObject,
        lighting: &schema::RawLighting,
        named: &Named,
    ) -> Result<Object> {
        let mesh = self.mesh_source(o)?;
        let subdivide = *o.subdivide.get_ref();
        if subdivide > 8 {
            return Err(self.err(
                o.subdivide.span(),
                "subdivide must be at most 8 (4^8 triangles per triangle)",
            ));
        }
        let scale = v3(*o.scale.get_ref());
        if scale.abs().min_element() < 1e-12 {
            return Err(self.err(
                o.scale.span(),
                "scale must be at least 1e-12 in size on every axis (zero would flatten the object)",
            ));
        }
        self.gpu_vec3(&o.translate, "translate")?;
        let rotate = v3(*o.rotate.get_ref());
        let rotation = DMat4::from_rotation_z(rotate.z.to_radians())
            * DMat4::from_rotation_y(rotate.y.to_radians())
            * DMat4::from_rotation_x(rotate.x.to_radians());
        let transform = DMat4::from_translation(v3(*o.translate.get_ref()))
            * rotation
            * DMat4::from_scale(scale);

        let material = match o.material.get_ref() {
            MaterialRef::Default => Material::default(),
            MaterialRef::Inline(m) => self.material(m)?,
            MaterialRef::Name(name) => {
                let wanted = material::canonical_name(name);
                if let Some(&i) = named.index.get(&wanted) {
                    named.list[i].1
                } else if let Some(entry) = material::lookup(name) {
                    entry.material()
                } else {
                    let candidates = named
                        .list
                        .iter()
                        .map(|(n, _)| n.as_str())
                        .chain(material::TABLE.iter().map(|e| e.name));
                    let hint = material::nearest(name, candidates)
                        .map(|n| format!("; did you mean \"{n}\"?"))
                        .unwrap_or_default();
                    return Err(self.err(
                        o.material.span(),
                        format!(
                            "unknown material \"{name}\"{hint} (`shadelab materials` lists them)"
                        ),
                    ));
                }
            }
        };
        let surface = match &o.surface {
            None => Surface::Mesh,
            Some(s) => {
                let surface = *s.get_ref();
                if surface == Surface::RayCast {
                    if !matches!(mesh, MeshSource::Sphere { .. }) {
                        return Err(self.err(
                            s.span(),
                            format!(
                                "surface = \"ray-cast\" is for spheres only; this object is {}",
                                mesh.describe()
                            ),
                        ));
                    }
                    if o.shading.is_some_and(|sh| sh != Shading::Phong) {
                        return Err(self.err(
                            s.span(),
                            "a ray-cast sphere is lit per fragment: its shading is phong",
                        ));
                    }
                    if o.texture.is_some() {
                        return Err(self.err(
                            s.span(),
                            "a ray-cast sphere has no texture coordinates: draw a textured sphere with surface = \"mesh\"",
                        ));
                    }
                }
                surface
            }
        };
        let is_file = matches!(mesh, MeshSource::File { .. });
        let closed = matches!(
            mesh,
            MeshSource::Sphere { .. } | MeshSource::Cube | MeshSource::Torus { .. }
        );
        let texture = match &o.texture {
            None => None,
            Some(name) => Some(self.texture(name, o)?),
        };
        Ok(Object {
            texture,
            specular_texture: None,
            emission_texture: None,
            vertex_colors: o.vertex_colors,
            visible: true,
            mesh,
            subdivide,
            normals: o.normals,
            weld: o.weld,
            weld_tolerance: {
                let t = o.weld_tolerance.get_ref().0;
                if t.is_nan() || t < 0.0 || !schema::fits_f32(t) {
                    return Err(self.err(
                        o.weld_tolerance.span(),
                        "weld_tolerance must be a finite distance >= 0",
                    ));
                }
                t
            },
            material,
            file_materials: matches!(o.material.get_ref(), MaterialRef::Default),
            cast_shadows: o.cast_shadows,
            receive_shadows: o.receive_shadows,
            shading: if surface == Surface::RayCast {
                Shading::Phong
            } else {
                o.shading.unwrap_or(lighting.shading)
            },
            model: o.model.unwrap_or(lighting.model),
            interpolation: o.interpolation.unwrap_or(lighting.interpolation),
            // Built-in meshes are known closed or open; an OBJ file's is
            // decided when it is read (`Cull::Auto`).
            cull: match o.cull {
                Some(Cull::Auto) | None if closed => Cull::Back,
                Some(Cull::Auto) | None if is_file => Cull::Auto,
                Some(Cull::Auto) | None => Cull::None,
                Some(c) => c,
            },
            transform,
            viewport: None,
            at: FileLoc::file(self.path),
            lights: None,
            auto_quality: o.quality.unwrap_or(lighting.quality) == schema::Quality::Auto,
            simplify: None,
            normal_matrix: o.normal_matrix,
            surface,
        })
    }
}

/// How far from the eye a light or a vertex may be: the shaders square
/// eye-space distances in f32 (`safe_normalize`), which overflows past
/// about 1.8e19; under 1e18, a difference of two such points squares to
/// under 4e36.
pub const MAX_EYE_REACH: f64 = 1e18;

/// A positional light's distance from the eye, where it is beyond
/// `MAX_EYE_REACH` (or not finite).
fn light_beyond_reach(light: &Light, camera: &Camera) -> Option<f64> {
    let eye = light.to_eye(&camera.view());
    let d = eye.position.length();
    (!eye.directional && (!d.is_finite() || d > MAX_EYE_REACH)).then_some(d)
}

fn light_reach_message(d: f64) -> String {
    format!(
        "it is {d:.2e} units from the eye, beyond {MAX_EYE_REACH:.0e}: the GPU squares eye-space \
         distances in 32-bit floats; move it nearer or make it directional"
    )
}

/// Whether every f64 value in `v` is finite in the GPU's f32.
fn all_fit_f32(v: &[f64]) -> bool {
    v.iter().all(|x| (*x as f32).is_finite())
}

/// Whether a light's eye-space values, seen from `camera`, fit the GPU's
/// 32-bit floats.
fn light_fits_f32(light: &Light, camera: &Camera) -> bool {
    let eye = light.to_eye(&camera.view());
    [
        eye.position,
        eye.ambient,
        eye.diffuse,
        eye.specular,
        eye.spot_direction,
        eye.attenuation,
    ]
    .iter()
    .all(|v| all_fit_f32(&v.to_array()))
}

/// Whether an object's matrices, seen from `camera`, are finite in the
/// f32 the GPU gets as well as in f64 (no NaN or Inf may reach a pixel).
fn object_fits_f32(object: &Object, camera: &Camera) -> bool {
    let t = camera.transforms(&object.transform);
    all_fit_f32(&t.mvp.to_cols_array())
        && all_fit_f32(&t.model_view.to_cols_array())
        && all_fit_f32(&t.normal.to_cols_array())
}

#[cfg(test)]
mod tests;

/// Whether `method` can serve these objects; if not, the object at fault
/// and why.
pub fn check_reflection_method(
    method: schema::ReflectionMethod,
    objects: &[Object],
) -> std::result::Result<(), (usize, String)> {
    use schema::ReflectionMethod;
    if !objects.iter().any(Object::optical) {
        return Ok(());
    }
    match method {
        ReflectionMethod::RayCast => {
            if objects.len() > MAX_TRACED {
                return Err((
                    MAX_TRACED,
                    format!(
                        "reflection_method = \"ray-cast\" traces among at most {MAX_TRACED} objects, \
                         this scene has {}: use \"auto\" or \"cube-map\"",
                        objects.len()
                    ),
                ));
            }
            if let Some(i) = objects.iter().position(|o| !o.traceable()) {
                return Err((i, format!(
                    "reflection_method = \"ray-cast\" traces built-in spheres and planes (not subdivided) \
                     only; object {} is {}: use \"auto\" or \"cube-map\"",
                    i + 1,
                    objects[i].mesh.describe()
                )));
            }
        }
        ReflectionMethod::Planar => {
            if let Some(i) = objects.iter().position(|o| o.optical() && !o.flat()) {
                return Err((i, format!(
                    "reflection_method = \"planar\" mirrors built-in planes only; object {} reflects or \
                     refracts and is {}: use \"auto\" or \"cube-map\"",
                    i + 1,
                    objects[i].mesh.describe()
                )));
            }
        }
        ReflectionMethod::CubeMap | ReflectionMethod::Auto => {}
    }
    Ok(())
}
